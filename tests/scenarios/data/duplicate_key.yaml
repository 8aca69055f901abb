# zeta is written twice; yaml-cpp would silently keep one of them.
name: duplicate_key
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
    omega: "300 Hz"
    zeta: 0.785
    zeta: 0.9
cases:
  - "500 nm"
