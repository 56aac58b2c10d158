# Instruction → plan cases over the built-in apartment map, for the rules backend
# (tests/test_llm_rules.py) and its benchmark (benchmarks/bench_parse.py).
# Each case: text, then what the plan must say. `constraints` lists [name, kind, margin]
# with kind po (potential_obstacle) or sz (safety_zone). `clarify: [words...]` means the
# plan must ask, and the question must contain each word (the candidates it names).
# Omitted keys: task goto, vip null, goal null, via [], constraints [], no clarify.

# --- the benchmark tests (lim2n/envs/scenarios/tests.yaml) ---
- {text: "Go to the fridge.", goal: fridge}
- {text: "Go to the box, and don't step on the carpet.", goal: box, constraints: [[carpet, po, 0.0]]}
- {text: "Go to the fridge and keep half a metre away from the glass cabinet.", goal: fridge, constraints: [[glass_cabinet, sz, 0.5]]}
- {text: "Go to the sofa, passing by the bookshelf.", goal: sofa, via: [bookshelf]}
- {text: "Go to the sofa by way of the bookshelf. Don't walk on the carpet, and keep 0.5 m away from the box.", goal: sofa, via: [bookshelf], constraints: [[carpet, po, 0.0], [box, sz, 0.5]]}
- {text: "Go to the armchair. Stay off the carpet and keep 40 cm from the dining table.", goal: armchair, constraints: [[carpet, po, 0.0], [dining_table, sz, 0.4]]}
- {text: "Follow Robin.", task: follow, vip: 1}
- {text: "Guide Alex to the fridge.", task: guide, vip: 2, goal: fridge}
# --- goto, many ways ---
- {text: "take me to the couch please", goal: sofa}
- {text: "Head to the refrigerator", goal: fridge}
- {text: "navigate to the TV", goal: tv_stand}
- {text: "Could you drive over to the kitchen counter?", goal: kitchen_counter}
- {text: "I want to go to the bookcase", goal: bookshelf}
- {text: "please move to the crate", goal: box}
- {text: "The dining table, please.", goal: dining_table}
- {text: "GO TO THE GLASS CABINET", goal: glass_cabinet}
- {text: "head over to the t.v. stand", goal: tv_stand}
- {text: "Make your way to the arm chair", goal: armchair}
- {text: "get to the shelves", goal: bookshelf}
- {text: "bring me to the settee", goal: sofa}
- {text: "Drive to the fridge in the kitchen", goal: fridge}
- {text: "Can you reach the vitrine?", goal: glass_cabinet}
- {text: "go to the television stand", goal: tv_stand}
- {text: "Go to the box. Then go to the fridge.", goal: fridge, via: [box]}
# --- via points in order ---
- {text: "Go to the fridge via the box", goal: fridge, via: [box]}
- {text: "Head to the sofa passing the armchair and the bookshelf", goal: sofa, via: [armchair, bookshelf]}
- {text: "Stop at the box first, then go to the fridge", goal: fridge, via: [box]}
- {text: "Go to the fridge, but first stop at the bookshelf", goal: fridge, via: [bookshelf]}
- {text: "Before going to the sofa, stop at the box", goal: sofa, via: [box]}
- {text: "Visit the tv stand, then the box, and finally the fridge", goal: fridge, via: [tv_stand, box]}
- {text: "Take me to the couch by way of the table and the armchair", goal: sofa, via: [dining_table, armchair]}
- {text: "Go past the glass cabinet on your way to the kitchen counter", goal: kitchen_counter, via: [glass_cabinet]}
- {text: "Don't forget to pass by the bookshelf on your way to the sofa", goal: sofa, via: [bookshelf]}
- {text: "First go to the armchair, then to the box, then to the fridge", goal: fridge, via: [armchair, box]}
- {text: "Head to the box via the armchair and the bookshelf, then to the sofa", goal: sofa, via: [armchair, bookshelf, box]}
- {text: "After passing the sofa, go to the bookshelf", goal: bookshelf, via: [sofa]}
# --- constraints, with and without distances ---
- {text: "Go to the fridge while avoiding the rug", goal: fridge, constraints: [[carpet, po, 0.0]]}
- {text: "Navigate to the kitchen counter, keep 1 m away from the box and the sofa", goal: kitchen_counter, constraints: [[box, sz, 1.0], [sofa, sz, 1.0]]}
- {text: "Go to the sofa and keep clear of the glass cabinet", goal: sofa, constraints: [[glass_cabinet, sz, 0.3]]}
- {text: "Go to the sofa, keep a meter and a half from the box", goal: sofa, constraints: [[box, sz, 1.5]]}
- {text: "go to the box but don't get too close to the tv", goal: box, constraints: [[tv_stand, sz, 0.3]]}
- {text: "Go to the bookshelf and stay 50 cm away from the dining table", goal: bookshelf, constraints: [[dining_table, sz, 0.5]]}
- {text: "Go to the fridge without stepping on the mat", goal: fridge, constraints: [[carpet, po, 0.0]]}
- {text: "Keep well away from the glass cabinet and go to the fridge", goal: fridge, constraints: [[glass_cabinet, sz, 0.6]]}
- {text: "go to the armchair; steer clear of the carpet by 20 centimetres", goal: armchair, constraints: [[carpet, po, 0.2]]}
- {text: "Go to the sofa. Keep away from the box by a metre.", goal: sofa, constraints: [[box, sz, 1.0]]}
- {text: "Go to the fridge and never touch the glass cabinet", goal: fridge, constraints: [[glass_cabinet, sz, 0.3]]}
- {text: "drive to the tv stand, stay off the rugs and keep thirty cm from the boxes", goal: tv_stand, constraints: [[carpet, po, 0.0], [box, sz, 0.3]]}
- {text: "Go to the fridge, not the sofa", goal: fridge}
- {text: "Go to the dining table and keep a distance of 0.8 m from the kitchen counter", goal: dining_table, constraints: [[kitchen_counter, sz, 0.8]]}
- {text: "Go to the box but do not go near the armchair", goal: box, constraints: [[armchair, sz, 0.3]]}
# --- follow ---
- {text: "follow VIP05", task: follow, vip: 5}
- {text: "Please follow vip #3", task: follow, vip: 3}
- {text: "Stay behind person three and don't get too close to the box", task: follow, vip: 3, constraints: [[box, sz, 0.3]]}
- {text: "accompany Alex", task: follow, vip: 2}
- {text: "Keep up with VIP 12", task: follow, vip: 12}
- {text: "follow pedestrian number 4 and avoid the carpet", task: follow, vip: 4, constraints: [[carpet, po, 0.0]]}
- {text: "Walk behind Robin", task: follow, vip: 1}
# --- guide ---
- {text: "guide VIP 5 to the fridge, pass by the bookshelf, don't step on the carpet, keep clear of the glass cabinet", task: guide, vip: 5, goal: fridge, via: [bookshelf], constraints: [[carpet, po, 0.0], [glass_cabinet, sz, 0.3]]}
- {text: "Escort vip #3 to the tv stand", task: guide, vip: 3, goal: tv_stand}
- {text: "Take Robin to the bookshelves", task: guide, vip: 1, goal: bookshelf}
- {text: "Lead person 2 to the TV, avoiding the carpets by 30 cm", task: guide, vip: 2, goal: tv_stand, constraints: [[carpet, po, 0.3]]}
- {text: "accompany Alex to the dining table", task: guide, vip: 2, goal: dining_table}
- {text: "Show Robin the way to the sofa", task: guide, vip: 1, goal: sofa}
- {text: "bring VIP seven to the kitchen counter via the box", task: guide, vip: 7, goal: kitchen_counter, via: [box]}
# --- clarification: never a guess ---
- {text: "Go to the piano", clarify: [piano, fridge, sofa]}
- {text: "Follow me", task: follow, clarify: [Robin, Alex, VIP]}
- {text: "Follow", task: follow, clarify: [Robin, Alex]}
- {text: "Guide Robin", task: guide, vip: 1, clarify: [guide, Robin, fridge]}
- {text: "Guide VIP 4", task: guide, vip: 4, clarify: [guide, "VIP 4"]}
- {text: "Follow Sam", task: follow, clarify: [sam, Robin, Alex]}
- {text: "Go to the sofa or the armchair", clarify: [sofa, armchair]}
- {text: "Please drive to the crate and avoid the lamp", clarify: [lamp, box]}
- {text: "go to the kitchen door", clarify: [kitchen door, fridge]}
- {text: "Go to the box and keep away from the box", clarify: [box]}
- {text: "Robin", task: follow, vip: 1, clarify: [follow, guide]}
- {text: "hello there", clarify: [Where, fridge]}
- {text: "Go to the sofa, keep 5 m from the box", clarify: [box, "2 m"]}
- {text: "Guide me to the fridge", task: guide, clarify: [VIP, Robin]}
- {text: "follow Robin or Alex", task: follow, clarify: [Robin, Alex]}
- {text: "Go past the bookshelf", clarify: [bookshelf, Where]}
# --- semantic roles (issue 18): pick-up place, ordered stops, hazards, rooms ---
- {text: "Take Alex to the fridge from the sofa", task: guide, vip: 2, goal: fridge}
- {text: "Meet Robin at the dining table and escort them to the sofa", task: guide, vip: 1, goal: sofa}
- {text: "Go with Robin, who is at the couch, to the fridge", task: guide, vip: 1, goal: fridge}
- {text: "Go to the box after passing the sofa and then the fridge", goal: box, via: [sofa, fridge]}
- {text: "Take person 2 to the fridge via the bookshelf and then the box", task: guide, vip: 2, goal: fridge, via: [bookshelf, box]}
- {text: "Please go to the fridge. There is a box on the floor, avoid it, and stay 50 cm from the dining table.", goal: fridge, constraints: [[box, sz, 0.3], [dining_table, sz, 0.5]]}
- {text: "Go to the sofa. Someone left a rug on the floor, keep off it.", goal: sofa, constraints: [[carpet, po, 0.0]]}
- {text: "Take Robin out of the armchair and over to the kitchen counter", task: guide, vip: 1, goal: kitchen_counter}
- {text: "navigate to the living room", clarify: [living room]}
- {text: "bring Sam from the sofa to the fridge", task: guide, clarify: [sam]}
