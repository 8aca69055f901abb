namespace pztsim { int scenarios_anchor() { return 0; } }
