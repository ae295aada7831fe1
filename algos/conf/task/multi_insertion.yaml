name: multi_insertion
