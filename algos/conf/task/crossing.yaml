name: crossing
