# trackpick line cell tuning, named by data/line_cell.yaml (`tuning:`): the settings of
# data/cell_tuning.yaml (every key left out keeps its value there, the code's default; keys,
# units and ranges in docs/configuration.md) with the line cell's quicker cycle.
pick_place:
  quickest_place_yaw: true           # the part's yaw on the platform for the quickest transfer there and back (joint 7 unwound on the way there)
  narrow_place_open: true            # the fingers open at the place only as far as clears the part (part_clearance_m a side)
  narrow_pre_grasp: true             # the pre-grasp opening the narrowest that clears the part (part_clearance_m a side): a shorter close
static:
  restart_on_way_back: true          # the belt restarts once the part is released and the arm leaves the platform (the next part comes meanwhile)
tracking:
  continuous:
    skip_initial_after_place: true   # after a place straight on to the next part or the ready pose (not by the initial point)
