name: placing
