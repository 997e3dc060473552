%YAML:1.0
---
# rgbdvio_sim --config: the simulator's defaults with the depth camera's noise switched off.
# Depth is still quantized to 1 mm and still has its holes, dropouts and invalid edge bands;
# only the Gaussian error of each reading (sigma_z(Z), docs/simulator.md "Depth") is gone.
# Use: run_suite.py --sim-config benchmarks/sim_configs/depth_noise_free.yaml --cache DIR
render:
   depth_noise: 0
