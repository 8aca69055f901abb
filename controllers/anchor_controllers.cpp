namespace pztsim { int controllers_anchor() { return 0; } }
