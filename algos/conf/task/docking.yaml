name: docking
