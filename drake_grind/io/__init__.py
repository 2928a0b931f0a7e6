"""Programs out and logs in: the tuned job exported for a robot controller (CSV, JSON, KUKA
KRL, ABB RAPID, URScript, ros2_controllers and FZI controller parameters) and recorded runs
read in (CSV with a column map, ROS 2 bags)."""
