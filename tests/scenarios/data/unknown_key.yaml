# A misspelt key in a controller: the loader suggests the right one.
name: unknown_key
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
    omgea: "300 Hz"
    zeta: 0.785
cases:
  - "500 nm"
