# Type stubs of the compiled module rgbdvio (python/*.cpp). tests/python/test_stubs.py checks
# that every name, member and parameter here is the module's, and the reverse.
import os
from typing import Any, Iterator, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_PathLike = Union[str, os.PathLike]
_ArrayLike = npt.ArrayLike
_Vector = npt.NDArray[np.float64]

class Error(RuntimeError): ...
class ConfigError(Error): ...
class DataError(Error): ...
class InputError(Error): ...

# ---- geometry, IMU, two-view solvers ----

class PinholeCamera:
    def __init__(
        self,
        width: int,
        height: int,
        fx: float,
        fy: float,
        cx: float,
        cy: float,
        distortion: Optional[Sequence[float]] = None,
    ) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...
    @property
    def distortion(self) -> Tuple[float, float, float, float]: ...
    @property
    def K(self) -> _Vector: ...
    def project(self, p_c: _ArrayLike, jacobian: bool = False) -> Union[_Vector, Tuple[_Vector, _Vector]]: ...
    def unproject(self, uv: _ArrayLike, depth: Optional[_ArrayLike] = None) -> _Vector: ...
    def pixel_to_normalized(self, uv: _ArrayLike) -> _Vector: ...
    def normalized_to_pixel(self, xy: _ArrayLike) -> _Vector: ...
    def distort(self, xy: _ArrayLike) -> _Vector: ...
    def undistort(self, xy_d: _ArrayLike) -> _Vector: ...
    def is_in_image(self, uv: _ArrayLike, border_px: float = 0.0) -> bool: ...

class ImuNoise:
    gyro_noise_density: float
    accel_noise_density: float
    gyro_random_walk: float
    accel_random_walk: float
    def __init__(
        self,
        gyro_noise_density: float = ...,
        accel_noise_density: float = ...,
        gyro_random_walk: float = ...,
        accel_random_walk: float = ...,
    ) -> None: ...

class NavState:
    t_ns: int
    p_w_b: _Vector
    q_w_b: _Vector  # [x, y, z, w]
    v_w_b: _Vector
    accel_bias: _Vector
    gyro_bias: _Vector
    def __init__(
        self,
        t_ns: int = 0,
        p_w_b: Optional[_ArrayLike] = None,
        q_w_b: Optional[_ArrayLike] = None,
        v_w_b: Optional[_ArrayLike] = None,
        accel_bias: Optional[_ArrayLike] = None,
        gyro_bias: Optional[_ArrayLike] = None,
    ) -> None: ...
    @property
    def T_w_b(self) -> _Vector: ...

def gravity_vector(g_norm: float = 9.81) -> _Vector: ...

class PreintegrationOptions:
    max_gap_s: float
    gap_step_s: float
    gap_accel_std: float
    gap_gyro_std: float
    def __init__(
        self,
        max_gap_s: float = 0.05,
        gap_step_s: float = 0.0,
        gap_accel_std: float = 2.0,
        gap_gyro_std: float = 1.0,
    ) -> None: ...

class Preintegration:
    def __init__(
        self,
        accel_bias: Optional[_ArrayLike] = None,
        gyro_bias: Optional[_ArrayLike] = None,
        noise: ImuNoise = ...,
        options: PreintegrationOptions = ...,
    ) -> None: ...
    def add(self, t_ns: int, gyro: _ArrayLike, accel: _ArrayLike) -> str: ...
    def add_samples(self, t_ns: _ArrayLike, gyro: _ArrayLike, accel: _ArrayLike) -> list[str]: ...
    def repropagate(self, accel_bias: _ArrayLike, gyro_bias: _ArrayLike) -> None: ...
    @property
    def num_samples(self) -> int: ...
    @property
    def start_time_ns(self) -> int: ...
    @property
    def end_time_ns(self) -> int: ...
    @property
    def delta_time(self) -> float: ...
    @property
    def gap_time(self) -> float: ...
    @property
    def delta_p(self) -> _Vector: ...
    @property
    def delta_v(self) -> _Vector: ...
    @property
    def delta_q(self) -> _Vector: ...
    @property
    def delta_R(self) -> _Vector: ...
    @property
    def linearization_accel_bias(self) -> _Vector: ...
    @property
    def linearization_gyro_bias(self) -> _Vector: ...
    @property
    def covariance(self) -> _Vector: ...
    @property
    def jacobian(self) -> _Vector: ...
    def corrected_delta_p(self, accel_bias: _ArrayLike, gyro_bias: _ArrayLike) -> _Vector: ...
    def corrected_delta_v(self, accel_bias: _ArrayLike, gyro_bias: _ArrayLike) -> _Vector: ...
    def corrected_delta_q(self, gyro_bias: _ArrayLike) -> _Vector: ...
    def predict(self, state_i: NavState, gravity_w: _ArrayLike) -> NavState: ...
    def residual(self, state_i: NavState, state_j: NavState, gravity_w: _ArrayLike) -> _Vector: ...

class RelativePoseResult:
    @property
    def ok(self) -> bool: ...
    @property
    def failure(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def R_ji(self) -> _Vector: ...
    @property
    def t_ji(self) -> _Vector: ...
    @property
    def inliers(self) -> npt.NDArray[np.bool_]: ...
    @property
    def num_inliers(self) -> int: ...
    @property
    def num_depth_inliers(self) -> int: ...

class HybridPnPOptions:
    focal_length_px: float
    ransac_threshold_px: float
    ransac_confidence: float
    ransac_max_iterations: int
    min_correspondences: int
    min_inliers: int
    min_depth_points: int
    min_parallax_px: float
    pixel_sigma_px: float
    rotation_sigma_deg: float
    refine_essential: bool
    refine: bool
    refine_rotation: bool
    robust_loss_scale: float
    depth_outlier_sigma: float
    def __init__(self) -> None: ...

class HybridPnP:
    def __init__(self, options: HybridPnPOptions = ...) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def options(self) -> HybridPnPOptions: ...
    def solve(
        self,
        xy_i: _ArrayLike,
        xy_j: _ArrayLike,
        depth_i: Optional[_ArrayLike] = None,
        depth_j: Optional[_ArrayLike] = None,
    ) -> RelativePoseResult: ...
    def solve_translation(
        self,
        xy_i: _ArrayLike,
        xy_j: _ArrayLike,
        depth_i: _ArrayLike,
        R_ji: _ArrayLike,
        use: Optional[_ArrayLike] = None,
    ) -> RelativePoseResult: ...

class EpnpRansacOptions:
    focal_length_px: float
    ransac_threshold_px: float
    ransac_confidence: float
    ransac_max_iterations: int
    min_depth_points: int
    min_inliers: int
    refine: bool
    epipolar_threshold_px: float
    def __init__(self) -> None: ...

class EpnpRansac:
    def __init__(self, options: EpnpRansacOptions = ...) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def options(self) -> EpnpRansacOptions: ...
    def solve(
        self,
        xy_i: _ArrayLike,
        xy_j: _ArrayLike,
        depth_i: Optional[_ArrayLike] = None,
        depth_j: Optional[_ArrayLike] = None,
    ) -> RelativePoseResult: ...

# ---- sensors and datasets ----

class DepthSensorParams:
    depth_scale: float
    min_depth_m: float
    max_depth_m: float
    near_depth_m: float
    def __init__(self) -> None: ...

class Calibration:
    camera: PinholeCamera
    T_b_c: _Vector  # camera to IMU body, 4x4
    imu_noise: ImuNoise
    depth: DepthSensorParams
    g_norm: float
    td_s: float
    rolling_shutter_tr_s: float
    depth_td_s: float
    accel_scale: float
    source: str
    def __init__(self) -> None: ...

def load_calibration(path: _PathLike) -> Calibration: ...

class ImuSample:
    t_ns: int
    gyro: _Vector
    accel: _Vector
    def __init__(self, t_ns: int, gyro: _ArrayLike, accel: _ArrayLike) -> None: ...
    @property
    def kind(self) -> str: ...  # "imu"

class Frame:
    t_ns: int
    def __init__(self, t_ns: int, image: np.ndarray, depth: Optional[np.ndarray] = None) -> None: ...
    @property
    def image(self) -> npt.NDArray[np.uint8]: ...  # read-only view, (H, W) or (H, W, 3) BGR
    @property
    def depth(self) -> Optional[npt.NDArray[np.float32]]: ...  # read-only view, metres
    @property
    def has_depth(self) -> bool: ...
    @property
    def kind(self) -> str: ...  # "frame"

class Trajectory:
    def __init__(
        self,
        t_ns: _ArrayLike,
        positions: _ArrayLike,
        quaternions: _ArrayLike,
        velocities: Optional[_ArrayLike] = None,
    ) -> None: ...
    @staticmethod
    def read(path: _PathLike) -> Trajectory: ...
    def save(self, path: _PathLike, format: str = "tum") -> None: ...
    def __len__(self) -> int: ...
    @property
    def t_ns(self) -> npt.NDArray[np.int64]: ...
    @property
    def t_s(self) -> _Vector: ...
    @property
    def positions(self) -> _Vector: ...
    @property
    def quaternions(self) -> _Vector: ...  # [x, y, z, w]
    @property
    def velocities(self) -> _Vector: ...
    def tum(self) -> _Vector: ...

class Dataset:
    def __iter__(self) -> Iterator[Union[ImuSample, Frame]]: ...
    def __next__(self) -> Union[ImuSample, Frame]: ...
    @property
    def calibration(self) -> Optional[Calibration]: ...
    def ground_truth(self) -> Optional[Trajectory]: ...
    @property
    def description(self) -> str: ...
    @property
    def contents(self) -> dict[str, bool]: ...
    @property
    def frame_count(self) -> int: ...
    @property
    def frames_read(self) -> int: ...
    @property
    def imu_samples_read(self) -> int: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def name(self) -> str: ...
    def close(self) -> None: ...

def open_dataset(
    path: _PathLike,
    calibration: Optional[_PathLike] = None,
    *,
    load_depth: bool = True,
    prefetch: bool = False,
    sim_duration: Optional[float] = None,
    sim_seed: Optional[int] = None,
) -> Dataset: ...

# ---- estimation, runs, simulation, evaluation ----

_Config = Union[None, _PathLike, dict[str, Any]]

class FrameResult:
    @property
    def t_ns(self) -> int: ...
    @property
    def status(self) -> str: ...  # initializing, ok, degraded_vio, imu_only, lost
    @property
    def has_pose(self) -> bool: ...
    @property
    def state(self) -> Optional[NavState]: ...
    @property
    def is_keyframe(self) -> bool: ...
    @property
    def num_features(self) -> int: ...
    @property
    def num_features_with_depth(self) -> int: ...
    @property
    def num_landmarks(self) -> int: ...
    @property
    def td_s(self) -> float: ...
    @property
    def T_b_c(self) -> _Vector: ...
    @property
    def depth_scale(self) -> float: ...
    @property
    def imu_chi2(self) -> float: ...
    @property
    def landmarks_kept(self) -> int: ...
    @property
    def landmarks_kept_free(self) -> int: ...
    @property
    def landmarks_rejected(self) -> int: ...
    @property
    def landmarks_rejected_fixed(self) -> int: ...
    @property
    def sigma_tau_px(self) -> float: ...
    @property
    def kappa_s(self) -> float: ...
    @property
    def timing(self) -> dict[str, float]: ...
    @property
    def message(self) -> str: ...

class Estimator:
    def __init__(self, config: _Config = None, *, calibration: Union[Calibration, _PathLike, None] = None) -> None: ...
    def add_imu(
        self,
        t_ns: Union[int, _ArrayLike, ImuSample],
        gyro: Optional[_ArrayLike] = None,
        accel: Optional[_ArrayLike] = None,
    ) -> Optional[NavState]: ...
    def add_frame(
        self,
        frame: Union[Frame, int],
        image: Optional[np.ndarray] = None,
        depth: Optional[np.ndarray] = None,
    ) -> FrameResult: ...
    def poses(self) -> Trajectory: ...
    def reset(self) -> None: ...
    @property
    def stats(self) -> dict[str, Union[int, float]]: ...
    @property
    def options(self) -> dict[str, str]: ...

def estimator_options(
    config: _Config = None,
    *,
    calibration: Union[Calibration, _PathLike, None] = None,
    mode: str = "rgbdvio",
) -> dict[str, str]: ...

class RunResult:
    @property
    def trajectory(self) -> Trajectory: ...
    @property
    def frames(self) -> dict[str, Any]: ...  # per-frame columns (numpy arrays; message: list[str])
    @property
    def stats(self) -> dict[str, Union[int, float]]: ...
    @property
    def evaluation(self) -> Optional[dict[str, Any]]: ...
    @property
    def evaluation_error(self) -> Optional[str]: ...
    @property
    def options(self) -> dict[str, str]: ...
    @property
    def description(self) -> str: ...
    @property
    def mode(self) -> str: ...
    @property
    def wall_s(self) -> float: ...

def run(
    dataset: Union[_PathLike, Dataset],
    config: _Config = None,
    mode: str = "rgbdvio",
    *,
    calibration: Optional[_PathLike] = None,
    estimate_td: Optional[bool] = None,
    estimate_extrinsic: Optional[bool] = None,
    estimate_depth_scale: Optional[bool] = None,
    threads: int = 1,
    faults: Optional[str] = None,
    max_frames: Optional[int] = None,
    gt: Union[None, bool, _PathLike, Trajectory] = None,
    prefetch: bool = True,
    sim_duration: Optional[float] = None,
    sim_seed: Optional[int] = None,
) -> RunResult: ...

def evaluate(
    gt: Union[_PathLike, Trajectory],
    est: Union[_PathLike, Trajectory],
    *,
    max_diff: float = 0.02,
    sim3: bool = False,
    rpe_delta_m: float = 1.0,
    rpe_delta_s: float = 1.0,
) -> dict[str, Any]: ...

def builtin_trajectories() -> dict[str, str]: ...

def simulate(
    out: _PathLike,
    *,
    builtin: Optional[str] = None,
    trajectory: Optional[_PathLike] = None,
    config: Optional[_PathLike] = None,
    duration: Optional[float] = None,
    seed: Optional[int] = None,
    gravity: Optional[_ArrayLike] = None,
    quiet: bool = True,
) -> dict[str, Any]: ...
