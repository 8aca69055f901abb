namespace pztsim { int core_placeholder() { return 0; } }
