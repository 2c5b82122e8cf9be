"""Published parameters of wheeled robots (SI units)."""

TURTLEBOT3_BURGER: dict[str, float] = {
    "wheel_radius": 0.033,
    "track": 0.160,
    "v_max": 0.22,
    "omega_max": 2.84,
    "mass": 1.0,
}
"""ROBOTIS TurtleBot3 Burger (ROBOTIS e-Manual, TurtleBot3 specifications; the same wheel
radius 0.033 m and wheel separation 0.160 m are in ROBOTIS' turtlebot3 ROS packages):
wheel radius (m), track = wheel separation (m), maximum linear speed (m/s), maximum angular
speed (rad/s), mass (kg)."""

MECANUM_YOUBOT: dict[str, float] = {"wheel_radius": 0.0475, "half_length": 0.235,
                                    "half_width": 0.15}
"""KUKA youBot mobile base with four mecanum wheels, as used in Lynch & Park, "Modern
Robotics" (2017), §13.2 and its capstone project: wheel radius r (m), half the front-back
wheel distance l (m), half the side-side wheel distance w (m)."""
