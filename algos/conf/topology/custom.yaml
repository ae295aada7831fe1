# An explicit graph: topology.adjacency=[[0,1,1],[1,0,0],[1,0,0]] (n_robots is taken from it).
name: custom
