namespace pztsim { int scenarios_placeholder() { return 0; } }
