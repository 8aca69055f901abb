namespace pztsim { int models_placeholder() { return 0; } }
