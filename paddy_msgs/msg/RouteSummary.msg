# Predicted travel of a route under ideal following (dissertation Tables 12 and 14,
# eqs. 3.11-3.12). Distances in m, times in s.

float64 inner_work_distance
float64 headland_turning_distance
float64 outer_work_distance
float64 entry_exit_distance
float64 total_distance
float64 inner_work_time
float64 headland_turning_time
float64 outer_work_time
float64 entry_exit_time
float64 total_time

uint32 headland_passes         # n_h
uint32 inner_tracks            # n_i
float64 overlap                # adaptive overlap length w_o, m
float64 field_area             # m^2
float64 field_efficiency_distance  # eq. 3.12, 0..1
float64 field_efficiency_time      # eq. 3.11, 0..1
float64 plan_time              # planning alone, s
