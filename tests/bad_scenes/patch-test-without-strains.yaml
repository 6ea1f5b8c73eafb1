# expect: study = patch-test needs a patch_test section
name: patch-test-without-strains
study: patch-test
domain: {width: 0.1, height: 0.08}
grid: {dx: 0.005, m_r: 2.0}
material: {E: 10.0e9, nu: 0.25, rho: 1000.0}
