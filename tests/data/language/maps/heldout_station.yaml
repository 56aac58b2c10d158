# HELD OUT: never tune a parser on this map or on instructions over it.
# A 16 x 10 m railway station with a shop (lim2n map format v2): a ticket hall, a waiting
# area, a platform and a shop; three benches and two machines ("the bench" and "the machine"
# are ambiguous), a wet floor, a door mat and the tactile strip along the platform edge.
name: station
size: [16.0, 10.0]
walls:
  - [[8.0, 10.0], [8.0, 7.0]]      # waiting area | platform
  - [[11.0, 6.0], [16.0, 6.0]]     # shop | platform; the shop opens between x 8 and 11
objects:
  - {name: ticket_machine, center: [1.0, 0.4], size: [0.8, 0.5], aliases: [ticket vending machine, ticket kiosk]}
  - {name: information_desk, center: [4.0, 2.5], size: [1.6, 0.8], aliases: [info desk, help desk, information counter]}
  - {name: turnstile, center: [7.0, 2.5], size: [0.3, 1.6], aliases: [ticket barrier, gates]}
  - {name: bench_1, center: [1.0, 3.8], size: [1.5, 0.5], aliases: [first bench, bench one]}
  - {name: bench_2, center: [5.5, 4.3], size: [1.5, 0.5], aliases: [second bench, bench two]}
  - {name: wet_floor, center: [2.2, 1.4], size: [1.0, 0.8], laser_visible: false, aliases: [spill, puddle, wet patch]}
  - {name: vending_machine, center: [0.4, 9.0], size: [0.6, 0.8], aliases: [snack machine, drinks machine]}
  - {name: map_board, center: [4.0, 9.7], size: [1.2, 0.3], aliases: [station map, information board]}
  - {name: bench_3, center: [2.5, 7.0], size: [1.5, 0.5], aliases: [third bench, bench three]}
  - {name: trash_bin, center: [6.8, 5.6], size: [0.4, 0.4], aliases: [bin, rubbish bin, garbage can]}
  - {name: luggage_trolleys, center: [7.3, 8.5], size: [0.8, 1.2], aliases: [trolleys, luggage carts]}
  - {name: escalator, center: [9.0, 8.0], size: [0.9, 2.0]}
  - {name: elevator, center: [15.4, 9.4], size: [1.0, 1.0], aliases: [lift]}
  - {name: tactile_strip, center: [12.8, 6.4], size: [5.6, 0.4], laser_visible: false, aliases: [yellow line, tactile paving]}
  - {name: water_fountain, center: [13.0, 9.7], size: [0.5, 0.3], aliases: [drinking fountain]}
  - {name: checkout, center: [10.0, 1.0], size: [1.4, 0.6], aliases: [till, cash desk, checkout counter]}
  - {name: magazine_rack, center: [15.6, 3.0], size: [0.5, 1.8], aliases: [newspaper rack, newsstand]}
  - {name: drinks_cooler, center: [13.0, 5.5], size: [1.5, 0.5], aliases: [cooler, drinks fridge]}
  - {name: shopping_baskets, center: [14.0, 0.4], size: [0.6, 0.4], aliases: [baskets]}
  - {name: doormat, center: [8.6, 3.0], size: [0.6, 1.0], laser_visible: false, aliases: [door mat]}
regions:
  - {name: ticket_hall, polygon: [[0.0, 0.0], [8.0, 0.0], [8.0, 5.0], [0.0, 5.0]], aliases: [concourse, main hall]}
  - {name: waiting_area, polygon: [[0.0, 5.0], [8.0, 5.0], [8.0, 10.0], [0.0, 10.0]], aliases: [waiting room]}
  - {name: platform, polygon: [[8.0, 6.0], [16.0, 6.0], [16.0, 10.0], [8.0, 10.0]], aliases: [platform area]}
  - {name: shop, polygon: [[8.0, 0.0], [16.0, 0.0], [16.0, 6.0], [8.0, 6.0]], aliases: [store, convenience store]}
people:
  - {name: Priya, id: 11}
  - {name: Omar, id: 12}
  - {name: Chen, id: 13}
  - {name: Luca, id: 14}
  - {name: Nora, id: 21}
