# A 10 x 8 m studio flat, one open room crowded with furniture (lim2n map format v2): a
# lounge, a sleeping nook, a kitchenette and a work corner with no walls between them. Every
# two pieces stand at least 0.8 m apart, and each stands flush with a wall or 0.8 m or more
# off it: narrow gaps, all passable. Held out of training
# (configs/maps/suite/heldout.yaml).
name: studio
size: [10.0, 8.0]
objects:
  - {name: galley_counter, center: [8.0, 7.7], size: [3.0, 0.6], aliases: [kitchenette counter, worktop]}
  - {name: mini_fridge, center: [9.7, 6.2], size: [0.6, 0.6], aliases: [small fridge]}
  - {name: bistro_table, center: [7.6, 6.0], size: [0.8, 0.8], aliases: [small table]}
  - {name: daybed, center: [1.05, 7.45], size: [2.0, 1.0], aliases: [bed]}
  - {name: armoire, center: [3.6, 7.7], size: [1.2, 0.6], aliases: [wardrobe, clothes cupboard]}
  - {name: floor_lamp, center: [2.6, 5.6], size: [0.35, 0.35], aliases: [lamp, standing lamp]}
  - {name: sectional_sofa, center: [1.35, 0.5], size: [2.6, 0.9], aliases: [sectional, sofa]}
  - {name: ottoman, center: [1.4, 2.1], size: [0.6, 0.6], aliases: [footstool, pouf]}
  - {name: bean_bag, center: [3.6, 2.0], size: [0.7, 0.7], aliases: [beanbag]}
  - {name: media_shelf, center: [4.2, 0.25], size: [1.4, 0.4], aliases: [tv shelf]}
  - {name: work_desk, center: [8.5, 0.35], size: [1.4, 0.6], aliases: [desk, computer desk]}
  - {name: filing_cabinet, center: [9.7, 1.8], size: [0.5, 0.6], aliases: [file cabinet]}
  - {name: room_divider, center: [6.0, 3.0], size: [0.4, 1.6], aliases: [divider shelf, partition shelf]}
  - {name: potted_plant, center: [5.0, 5.0], size: [0.5, 0.5], aliases: [plant, fern]}
  - {name: coat_rack, center: [9.7, 4.0], size: [0.4, 0.4], aliases: [coat stand]}
  - {name: yoga_mat, center: [8.5, 3.2], size: [1.8, 0.6], laser_visible: false, aliases: [mat, exercise mat]}
regions:
  - {name: lounge, polygon: [[0.0, 0.0], [5.0, 0.0], [5.0, 4.0], [0.0, 4.0]], aliases: [living area]}
  - {name: sleeping_nook, polygon: [[0.0, 4.0], [5.0, 4.0], [5.0, 8.0], [0.0, 8.0]], aliases: [bed area]}
  - {name: kitchenette, polygon: [[5.0, 4.0], [10.0, 4.0], [10.0, 8.0], [5.0, 8.0]], aliases: [kitchen]}
  - {name: work_corner, polygon: [[5.0, 0.0], [10.0, 0.0], [10.0, 4.0], [5.0, 4.0]], aliases: [office, study]}
people:
  - {name: Ines, id: 1}
  - {name: Kai, id: 2}
