name: insertion
