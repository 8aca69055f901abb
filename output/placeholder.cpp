namespace pztsim { int output_placeholder() { return 0; } }
