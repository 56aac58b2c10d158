# The paper's Static Scenario: the six tests on the fixed map, no moving people.
name: static
map: apartment
tests: tests.yaml
episodes: 10
pedestrians: []
