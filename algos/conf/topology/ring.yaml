name: ring
kwargs: {}
adjacency: null
