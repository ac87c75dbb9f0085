tracking: {hover_height_m: 0.07, belt_plane_correction: false}
eye_in_hand: {updates: {min_updates: 4}, belt_edge: {votes: 80}}
localization: {mode: centroid_median_depth}
