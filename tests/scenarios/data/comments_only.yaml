# nothing but comments
#   name: not_a_scenario
