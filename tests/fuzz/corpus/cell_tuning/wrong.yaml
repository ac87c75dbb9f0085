kalman: {sigma_pos_m: .nan}
static: {recognition_attempts: 2.5}
trackng: 1
