"""Programs out and logs in: the tuned job exported for a robot controller (CSV, JSON, KUKA
KRL, ABB RAPID, URScript, ros2_controllers and FZI controller parameters) and recorded runs
read in (CSV with a column map, ROS 2 bags).

Importing the package is light (the command line's parser reads :data:`EXPORT_FORMAT_NAMES`);
the modules import Drake and the job planner.
"""

#: The ``--format`` names of ``drake-grind export`` (``io.export.EXPORT_FORMATS``'s keys).
EXPORT_FORMAT_NAMES = ("csv", "json", "krl", "rapid", "urscript", "ros2-admittance",
                       "fzi-force")
