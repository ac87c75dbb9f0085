grasps: []
