"""robot_sim: a 6-DOF arm in MuJoCo, Pinocchio IK and the execution of solved assemblies."""
