name: path
kwargs: {}
adjacency: null
