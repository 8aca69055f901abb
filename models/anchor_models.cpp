namespace pztsim { int models_anchor() { return 0; } }
