# The paper's printed omega = 2 pi 280 rad/s with zeta = 0.785 violates (40).
name: zeta_eq40
plant:
  type: model35
controllers:
  - name: nsc
    type: nsc
    omega: "280 Hz"
    zeta: 0.785
cases:
  - "500 nm"
