name: star
kwargs: {}
adjacency: null
