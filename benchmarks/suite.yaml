# The benchmark suite's configuration, read by benchmarks/Snakefile (docs/benchmarks.md).
# Any key can be overridden on the command line (snakemake ... --config seeds=[1,2,3]) or by a
# further file (--configfile my.yaml). Relative paths are from the repository's root; "{build}"
# stands for the build folder.

build: build          # the build folder: its bin/ holds rgbdvio_sim, rgbdvio_run, rgbdvio_eval, bench_init_hpnp
shared: ""            # the test data's folder (with data/vcu-rvi/); "" = $RGBDVIO_SHARED_DIR, else ../shared
cache: "{build}/bench_cache"   # sequences in CACHE/PROFILE/seedN/NAME, runs in CACHE/PROFILE/seedN/runs/
out: docs             # results.md, results.json and images/results/; with several profiles or seeds,
                      # one report per pair in OUT/PROFILE-seedN/

# One report per profile and seed (rgbdvio_sim --seed). A profile is a set of simulator
# settings: an rgbdvio_sim --config file of profile_files ("" = the simulator's defaults).
seeds: [1]
profiles: [default]
profile_files:
  default: ""
  depth_noise_free: benchmarks/sim_configs/depth_noise_free.yaml
  real_camera: benchmarks/sim_configs/real_camera.yaml
# Profiles shown beside the report's own: every mode on the same sequences and seed, one more
# accuracy table in section 1 of each report (no faults, no report of their own).
side_profiles: [real_camera]

# In the report's order; the first sequence also runs the full mode with --threads 2.
# vcu_rvi: a name or "all" (every ground-truth trajectory of data/vcu-rvi/groundtruth, sorted,
# with gravity from VINS-Mono's estimate of the real recording); builtin: rgbdvio_sim --builtin.
# duration: seconds (omitted = the whole trajectory).
sequences:
  - vcu_rvi: all
  - builtin: handheld_loop
    duration: 60
  - builtin: figure_eight
    duration: 60
  - builtin: static_start
    duration: 60
only: ""              # comma-separated names: only these sequences

modes: [rgbdvio, fixed_depth, no_depth, epnp_init]   # rgbdvio_run --mode; the first is the full method
threads2: true        # the full mode with the optimizer's threads on (--threads 2) on the first sequence
# Runs over one sequence share one reading of it (rgbdvio_run --batch): the ablation modes as one
# job, the faults of a sequence as another. false: every run is a job of its own (more jobs to
# spread over a cluster, each decoding the images again).
batch: true
hpnp_trials: 400      # bench_init_hpnp --table_only --trials N (section 3)

# The fault campaign (section 5): rgbdvio_run arguments per fault, times in seconds from the
# first event. Its table's first row, "none", is the full mode's own run.
fault_sequences: [handheld_loop, lab_simple1]
faults:
  - ["single frame drops 5 %", "--faults drop_p=0.05"]
  - ["frame burst 1 s", "--faults drop=12:13"]
  - ["depth outage 5 s", "--faults depth_outage=8:13"]
  - ["blank wall 1.5 s", "--faults blank=14:15.5"]
  - ["blank wall 3 s (loss)", "--faults blank=14:17"]
  - ["IMU gap 0.1 s", "--faults imu_gap=10:10.1"]
  - ["IMU gap 0.5 s (bridged)", "--faults imu_gap=10:10.5"]
  - ["IMU gap 1.5 s (bridged)", "--faults imu_gap=10:11.5"]
  - ["IMU gap 4 s (bridged)", "--faults imu_gap=10:14"]
  - ["IMU gap 6 s (loss)", "--faults imu_gap=10:16"]
  - ["stamp jitter 2 ms / 0.5 ms", "--faults frame_jitter_ms=2,imu_jitter_ms=0.5"]
  # The time offset and the extrinsic rotation are estimated by default; "held" rows hold them
  # at the calibration.
  - ["time offset 10 ms, held", "--faults td_ms=10 --no-estimate-td"]
  - ["time offset 10 ms", "--faults td_ms=10"]
  - ["time offset 30 ms, held", "--faults td_ms=30 --no-estimate-td"]
  - ["time offset 30 ms", "--faults td_ms=30"]
  - ["extrinsic rotation 1 deg, held", "--faults extrinsic_deg=1 --set estimate_extrinsic_rotation=false"]
  - ["extrinsic rotation 1 deg", "--faults extrinsic_deg=1"]
  - ["extrinsic rotation 2 deg, held", "--faults extrinsic_deg=2 --set estimate_extrinsic_rotation=false"]
  - ["extrinsic rotation 2 deg", "--faults extrinsic_deg=2"]
  - ["extrinsic rotation 5 deg, whole extrinsic online, prior 3 deg", "--faults extrinsic_deg=5 --estimate-extrinsic --set extrinsic_sigma_deg=3"]
  - ["no extrinsic error, whole extrinsic online", "--estimate-extrinsic"]
  - ["no calibration online", "--no-estimate-td --set estimate_extrinsic_rotation=false"]
  - ["depth scale +1 %", "--faults depth_scale=0.01"]
  - ["depth scale +2 %", "--faults depth_scale=0.02"]
  - ["depth scale +1 %, estimated", "--faults depth_scale=0.01 --estimate-depth-scale"]
  - ["depth scale +2 %, estimated", "--faults depth_scale=0.02 --estimate-depth-scale"]
  - ["depth scale -2 %, estimated", "--faults depth_scale=-0.02 --estimate-depth-scale"]
  - ["no depth scale error, estimated", "--estimate-depth-scale"]
  - ["motion blur 6 px", "--faults blur_px=6"]
only_faults: []       # fault names: only these faults

quick: 0              # --config quick=1: the CI-sized run, the keys below replacing those above
                      # (except the ones given on the command line)
quick_subset:
  cache: "{build}/suite_quick/cache"
  out: "{build}/suite_quick"
  sequences:
    - builtin: handheld_loop
      duration: 20
    - vcu_rvi: lab_simple1
      duration: 20
  fault_sequences: [handheld_loop]
  only_faults: ["frame burst 1 s", "blank wall 3 s (loss)", "time offset 30 ms"]
  hpnp_trials: 100
