namespace pztsim { int controllers_placeholder() { return 0; } }
