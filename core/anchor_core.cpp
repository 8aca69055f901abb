namespace pztsim { int core_anchor() { return 0; } }
