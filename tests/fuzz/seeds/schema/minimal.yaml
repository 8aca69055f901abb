name: t
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
    omega: 300 Hz
    zeta: 0.785
cases:
  - 500 nm
