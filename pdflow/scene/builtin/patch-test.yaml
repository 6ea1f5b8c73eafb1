name: patch-test
description: >-
  Homogeneous isotropic, uniaxial and shear strains: interior dilatation against tr(eps) and
  energy density against the classical plane-strain value.
units: SI
study: patch-test
domain: {width: 0.1, height: 0.08}           # m
grid: {dx: 0.005, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
boundaries: {left: free, right: free, bottom: free, top: free}
patch_test:
  # (eps_xx, eps_yy, eps_xy). The kinematics are geometrically exact, so the relative
  # departure from the linear theory is about |eps| / 8: strains of 1e-10 test the linear
  # calibration to round-off.
  strains:
    isotropic: [1.0e-10, 1.0e-10, 0.0]
    uniaxial: [1.0e-10, 0.0, 0.0]
    shear: [0.0, 0.0, 1.0e-10]
