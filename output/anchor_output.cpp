namespace pztsim { int output_anchor() { return 0; } }
