# Simulation tests (issue 6): paths relative to tests/.
dexpbd_test(simulation/world_test dexpbd::simulation)
dexpbd_test(simulation/execution_test dexpbd::simulation)
dexpbd_test(simulation/wrong_plan_test dexpbd::simulation)
dexpbd_test(simulation/settle_test dexpbd::simulation dexpbd::mapping)
