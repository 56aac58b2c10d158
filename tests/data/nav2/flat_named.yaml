# The Nav2 flat of flat.yaml with things named on it (lim2n map format v2).
name: nav2_flat
occupancy: flat.yaml
objects:
  - {name: fridge, center: [-0.6, 2.0], size: [0.6, 0.6], aliases: [refrigerator]}
  - {name: bed, center: [4.2, 1.4], size: [1.2, 1.6]}
  - {name: rug, center: [3.3, 1.6], size: [0.8, 0.8], laser_visible: false, aliases: [carpet]}
regions:
  - {name: kitchen, polygon: [[-0.9, 0.8], [1.95, 0.8], [1.95, 2.4], [-0.9, 2.4]], aliases: [cooking area]}
  - {name: bedroom, center: [3.5, 1.6], size: [2.9, 1.6], aliases: [sleeping room]}
  - {name: corridor, polygon: [[-0.9, -0.4], [4.9, -0.4], [4.9, 0.7], [-0.9, 0.7]], aliases: [hallway, hall]}
people:
  - {name: Robin, id: 1}
