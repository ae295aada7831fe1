name: complete
kwargs: {}
adjacency: null
