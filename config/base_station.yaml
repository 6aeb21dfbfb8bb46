# base_station_node: private parameters (loaded into ~). Unknown keys are an error.
robots: [follower]            # robot namespaces to listen to
map_frame: map
# output_dir: output/run      # set by the launch file
# world: ""                   # world name for report.json; default: from /sim/status
# seed: -1                    # seed for report.json; default: from /sim/status
merge_period_s: 2.0           # wall time between merged-map publications [s]
finish_on_sim_done: true      # export the run when /sim/status reports done
exit_when_done: false         # shut down after that export (the demo sets true)
final_data_timeout_s: 15.0    # wall time to wait for the robots' last grids after done [s]
merger:
  resolution_m: 0.05          # merged grid cell size [m]
  level_tolerance_m: 0.3      # floors closer in height are one level [m]
  ate_max_dt_s: 0.02          # estimate/ground-truth association window [s]
  log_odds:
    clamp_min: -2.0
    clamp_max: 3.5
