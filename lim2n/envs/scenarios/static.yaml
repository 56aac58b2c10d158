# The paper's Static Scenario: every test of the map with no one walking but the test's own
# person (the VIP of following and guiding).
name: static
map: apartment
episodes: 50
walkers: none
