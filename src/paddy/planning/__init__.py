"""Coverage planners: inner tracks, turns, headland passes, track order, tillage, puddling."""
