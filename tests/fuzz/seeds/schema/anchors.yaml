name: &n t
plant:
  type: model35
controllers:
  - &c {name: nsc, type: nsc, omega: 300 Hz, zeta: 0.785}
cases: [500 nm]
