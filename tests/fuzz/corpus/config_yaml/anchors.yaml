a: &x [1, 2, 3]
b: *x
c: {d: !!float 1e309, e: .nan}
