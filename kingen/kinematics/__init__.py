"""The maths layer, sympy only: forward kinematics (`fkine`), Jacobians (`jacobian`), the
ETS → DH factorisation (`factor`) and the closed-form IK (`ikine/`, one module per class).
No IR, no compiler, no checking: `kingen.verify` checks what is derived here."""
