name: multi_placing
