"""
swarmtrack C++ core (pybind11 bindings)
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['APF', 'APSOPF', 'ApfOptions', 'ApsoOptions', 'BodyModel', 'Camera', 'Estimate', 'FeatureExtractor', 'FeatureOptions', 'FrameReader', 'Likelihood', 'LikelihoodOptions', 'Observation', 'PF', 'PSOPF', 'PfOptions', 'PsoOptions', 'Tracker', 'apf_beta_for_survival', 'default_pose_parameters', 'default_shape', 'dof_names', 'hardware_threads', 'joint_names', 'kernel_level', 'limb_names', 'philox4x32_10', 'philox_normals', 'read_grey_bmp']
class BodyModel:
    """
    The Brown 31-DOF body model (immutable).
    """
    default_pose_vector: typing.ClassVar[numpy.ndarray]
    def __init__(self, limbs: typing.Any, lengths: typing.Any, motion_std: typing.Any, lower: typing.Any, upper: typing.Any, *, self_intersection_tolerance_mm: typing.SupportsFloat | typing.SupportsIndex = 0.0, periodic_dofs: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex] | None = None) -> None:
        """
        limbs (10, 4): bottom radius, top radius, x scale, y scale; lengths (18,) mm; motion_std, lower, upper (31,) as in PoseParameters.txt; self_intersection_tolerance_mm: how deep limbs may interpenetrate and the pose still be valid (0: not at all); periodic_dofs: the DOFs that are angles turning freely (limits kept but not tested, differences and means taken the short way round); None: the heading q2 when its limits span a whole turn.
        """
    def hard_prior_failure(self, pose: typing.Any) -> str:
        """
        why one pose (31,) fails the hard prior, in one line; '' when it is valid
        """
    def is_valid(self, poses: typing.Any, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.bool]:
        """
        (n, 31) -> (n,) within joint limits and not self-intersecting
        """
    def joint_centres(self, poses: typing.Any, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.float64]:
        """
        (n, 31) -> (n, 16, 3) in the order of joint_names
        """
    def limb_frames(self, poses: typing.Any, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.float64]:
        """
        (n, 31) -> (n, 10, 4, 4) world_from_limb, mm
        """
    def limb_penetrations(self, pose: typing.Any) -> list:
        """
        [(limb a, limb b, depth mm)] of the pairs of one pose (31,) the self-intersection test rejects, deepest first
        """
    def limit_violations(self, pose: typing.Any) -> list:
        """
        [(dof, value, lower, upper)] of each DOF of one pose (31,) outside its limits
        """
    def markers(self, poses: typing.Any, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.float64]:
        """
        (n, 31) -> (n, 15, 3) HumanEva markers, mm
        """
    def pair_depths(self, poses: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        (n, 31) -> (n, len(tested_pairs)) mm: the sum of the pair's inscribed radii at the axes' closest points less their distance (positive: interpenetrating; the test rejects depths above the tolerance)
        """
    def self_intersecting(self, poses: typing.Any, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> numpy.typing.NDArray[numpy.bool]:
        """
        (n, 31) -> (n,) some non-adjacent limbs intersect
        """
    def within_limits(self, poses: typing.Any) -> numpy.typing.NDArray[numpy.bool]:
        ...
    @property
    def cone_lengths(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        signed cone length of each limb along its local z (mm; the arms run along -z)
        """
    @property
    def lengths(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def limbs(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def lower(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def motion_std(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def periodic(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        (31,) bool: which DOFs are periodic
        """
    @property
    def periodic_dofs(self) -> list[int]:
        """
        the periodic DOFs, in order
        """
    @property
    def self_intersection_tolerance_mm(self) -> float:
        ...
    @property
    def tested_pairs(self) -> list[tuple[int, int]]:
        """
        the non-adjacent limb pairs of the self-intersection test
        """
    @property
    def upper(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class Camera:
    """
    Bouguet/OpenCV plumb-bob camera; x_cam = R x_world + T (mm).
    """
    def __init__(self, *, fx: typing.SupportsFloat | typing.SupportsIndex, fy: typing.SupportsFloat | typing.SupportsIndex, cx: typing.SupportsFloat | typing.SupportsIndex, cy: typing.SupportsFloat | typing.SupportsIndex, alpha: typing.SupportsFloat | typing.SupportsIndex = 0.0, dist: typing.Any = [0.0, 0.0, 0.0, 0.0, 0.0], R: typing.Any, T: typing.Any, width: typing.SupportsInt | typing.SupportsIndex = 0, height: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def p_in_cam(self, points: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        (n, 3) world -> (n, 3) camera coordinates, mm
        """
    def project(self, points: typing.Any, threads: typing.SupportsInt | typing.SupportsIndex = 0) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.bool]]:
        """
        (n, 3) world mm -> ((n, 2) pixels, (n,) in front); points behind the camera get pixel -1e6
        """
    @property
    def K(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        """
        OpenCV camera matrix; K[0, 1] = fx * alpha
        """
    @property
    def R(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        ...
    @property
    def T(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @property
    def alpha(self) -> float:
        ...
    @property
    def centre(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        camera centre in world coordinates, mm
        """
    @property
    def cx(self) -> float:
        ...
    @property
    def cy(self) -> float:
        ...
    @property
    def dist(self) -> typing.Annotated[list[float], "FixedSize(5)"]:
        """
        k1 k2 p1 p2 k3
        """
    @property
    def fx(self) -> float:
        ...
    @property
    def fy(self) -> float:
        ...
    @property
    def height(self) -> int:
        ...
    @property
    def width(self) -> int:
        ...
class FeatureOptions:
    """
    Options of the edge and silhouette maps (see features.hpp).
    """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def to_dict(self) -> dict:
        """
        the options as a dict (keyword arguments that rebuild them)
        """
    @property
    def blur_ksize(self) -> int:
        ...
    @property
    def blur_sigma(self) -> float:
        ...
    @property
    def edge_threshold(self) -> float:
        ...
    @property
    def foreground_odds(self) -> float:
        ...
    @property
    def gmm_components(self) -> int:
        ...
    @property
    def gmm_iterations(self) -> int:
        ...
    @property
    def mask_dilation_px(self) -> int:
        ...
    @property
    def mask_edges_with_silhouette(self) -> bool:
        ...
    @property
    def min_std(self) -> float:
        ...
class Observation:
    """
    One frame's feature maps, all cameras.
    """
    @typing.overload
    def __init__(self) -> None:
        """
        an empty observation, for FeatureExtractor.extract(..., out=...) to fill
        """
    @typing.overload
    def __init__(self, edge_maps: list, silhouette_maps: list) -> None:
        """
        From ready-made uint8 maps (255 = edge / foreground), one (H, W) array per camera.
        """
    def edge_map(self, camera: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.uint8]:
        """
        (H, W) uint8 edge distance map (255 on an edge)
        """
    def set_keypoints(self, keypoints: typing.Any) -> None:
        """
        2D keypoints per camera, for the likelihood's keypoint term: a list of one (k, 4) array per camera, rows (joint index, u, v, confidence in (0, 1]); None removes them. FeatureExtractor.extract clears them.
        """
    def silhouette_map(self, camera: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.uint8]:
        """
        (H, W) uint8 foreground map (255 foreground, 0 background)
        """
    @property
    def cameras(self) -> int:
        ...
    @property
    def keypoints(self) -> typing.Any:
        """
        the keypoints set_keypoints gave (one (k, 4) array per camera), or None
        """
class FeatureExtractor:
    """
    Builds Observations from images; learns one background model per camera.
    """
    def __init__(self, sizes: collections.abc.Sequence[tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex]], options: FeatureOptions = ..., threads: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        """
        sizes: (width, height) per camera, (0, 0) for any
        """
    def background_model(self, camera: typing.SupportsInt | typing.SupportsIndex) -> dict:
        """
        per-pixel mixture: means, stds (K, C, H, W), weights (K, H, W)
        """
    def extract(self, images: list, masks: typing.Any = None, out: Observation = None) -> Observation:
        """
        images: one uint8 (H, W) or (H, W, 3) RGB array per camera; masks: None or per camera a uint8 mask (non-zero = foreground) or None to use the learned background model; out: an Observation to overwrite and return (reusing its memory; it must not be the one a likelihood is evaluating)
        """
    def extract_files(self, images: collections.abc.Sequence[str], masks: typing.Any = None, mask_threshold: typing.SupportsInt | typing.SupportsIndex = 127, out: Observation = None) -> typing.Any:
        """
        extract() on BMP files, read straight into the maps' memory on the pool (the tracking loop's fast path): images, one path per camera; masks: None or per camera a mask's path (grey values above mask_threshold are foreground) or None for the background model. The same maps as extract() on the files' contents. None, with out unspecified, when a file is not one the core's reader takes (swarmtrack._core.read_grey_bmp says why): read that frame the general way, which reports what is wrong.
        """
    def has_background(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    def learn_background(self, camera: typing.SupportsInt | typing.SupportsIndex, frames: typing.Any) -> None:
        ...
    def views(self, cameras: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], threads: typing.SupportsInt | typing.SupportsIndex = -1) -> FeatureExtractor:
        """
        an extractor of these cameras (indices, in this order) sharing this one's learned background models; threads: of its pool (-1: this one's, 0: one per core)
        """
    @property
    def options(self) -> FeatureOptions:
        ...
class FrameReader:
    """
    BMP frames read and extracted one frame ahead on a C++ thread (frame_reader.hpp; swarmtrack.read_ahead uses it).
    """
    def __init__(self, extractor: FeatureExtractor, images: collections.abc.Sequence[collections.abc.Sequence[str]], masks: typing.Any = None, mask_threshold: typing.SupportsInt | typing.SupportsIndex = 127) -> None:
        """
        images[k][c]: frame k's image path of camera c; masks: None or masks[k][c] a path or None (the background model); grey values above mask_threshold are foreground. Frame 0 is read at once.
        """
    def close(self) -> None:
        """
        stop the thread (idempotent)
        """
    def next(self) -> tuple[Observation, typing.Any, float]:
        """
        (observation, refused, seconds): the next frame's maps (waits for them); refused is None, or (camera, why) for a frame with a file the core's reader does not take, whose maps are then for the caller to extract into observation the general way; seconds: the reader's time on the frame.
        """
    def stepped(self) -> None:
        """
        the tracker has the last frame (after its step, or just before it): the next may be read
        """
    @property
    def frames(self) -> int:
        ...
class LikelihoodOptions:
    """
    Sampling and terms of the likelihood (see likelihood.hpp).
    """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def to_dict(self) -> dict:
        """
        the options as a dict (keyword arguments that rebuild them)
        """
    @property
    def edge_cost_exponent(self) -> float:
        ...
    @property
    def edge_step_px(self) -> float:
        ...
    @property
    def floor_scale_mm(self) -> float:
        ...
    @property
    def floor_weight(self) -> float:
        ...
    @property
    def floor_z(self) -> float:
        ...
    @property
    def foreground_grid_px(self) -> float:
        ...
    @property
    def foreground_points(self) -> int:
        ...
    @property
    def foreground_weight(self) -> float:
        ...
    @property
    def keypoint_sigma_px(self) -> float:
        ...
    @property
    def keypoint_weight(self) -> float:
        ...
    @property
    def self_occlusion(self) -> bool:
        ...
    @property
    def silhouette_cost_exponent(self) -> float:
        ...
    @property
    def silhouette_grid_px(self) -> float:
        ...
    @property
    def threads(self) -> int:
        ...
    @property
    def use_edges(self) -> bool:
        ...
    @property
    def use_silhouettes(self) -> bool:
        ...
class Likelihood:
    """
    Edge + silhouette log-likelihood (Eq. 1-3).
    """
    def __init__(self, body: BodyModel, cameras: collections.abc.Sequence[Camera], options: LikelihoodOptions = ...) -> None:
        ...
    def evaluate(self, poses: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        (n, 31) -> (n,) log-likelihoods -sum_c (w_e + w_s)
        """
    def sample_points(self, pose: typing.Any) -> dict:
        """
        {'edge'|'silhouette': [camera][limb] -> ((k, 2) pixels, (k,) counted)} for one pose
        """
    def set_observation(self, observation: Observation) -> None:
        ...
    def terms(self, pose: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        (cameras, 6): w_e, w_s, edge sample count, silhouette sample count, w_f (the foreground term), w_k (the keypoint term)
        """
    @property
    def cameras(self) -> int:
        ...
    @property
    def options(self) -> LikelihoodOptions:
        ...
    @property
    def threads(self) -> int:
        ...
class PfOptions:
    """
    PF (Condensation) options: budget = particles.
    """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def to_dict(self) -> dict:
        """
        the options as a dict (keyword arguments that rebuild them)
        """
    @property
    def beta(self) -> float:
        ...
    @property
    def budget(self) -> int:
        ...
    @property
    def crossover_rate(self) -> float:
        ...
    @property
    def dynamics(self) -> typing.Any:
        ...
    @property
    def max_redraws(self) -> int:
        ...
    @property
    def noise_scale(self) -> float:
        ...
    @property
    def reflect_at_limits(self) -> bool:
        ...
    @property
    def seed(self) -> int:
        ...
    @property
    def survival_rate(self) -> float:
        ...
class ApfOptions:
    """
    APF options: budget = layers x particles per layer.
    """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def to_dict(self) -> dict:
        """
        the options as a dict (keyword arguments that rebuild them)
        """
    @property
    def budget(self) -> int:
        ...
    @property
    def covariance_decay(self) -> float:
        ...
    @property
    def crossover(self) -> bool:
        ...
    @property
    def crossover_rate(self) -> float:
        ...
    @property
    def dynamics(self) -> typing.Any:
        ...
    @property
    def layers(self) -> int:
        ...
    @property
    def max_redraws(self) -> int:
        ...
    @property
    def p0_scale(self) -> float:
        ...
    @property
    def reflect_at_limits(self) -> bool:
        ...
    @property
    def seed(self) -> int:
        ...
    @property
    def survival_rate(self) -> float:
        ...
class PsoOptions:
    """
    PSOPF options: max iterations = budget / particles.
    """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def to_dict(self) -> dict:
        """
        the options as a dict (keyword arguments that rebuild them)
        """
    @property
    def budget(self) -> int:
        ...
    @property
    def c1(self) -> float:
        ...
    @property
    def c2(self) -> float:
        ...
    @property
    def chi(self) -> float:
        ...
    @property
    def clamp_fraction(self) -> float:
        ...
    @property
    def crossover_rate(self) -> float:
        ...
    @property
    def dynamics(self) -> typing.Any:
        ...
    @property
    def early_stop(self) -> bool:
        ...
    @property
    def min_iterations(self) -> int:
        ...
    @property
    def neighbours(self) -> int:
        ...
    @property
    def p0_scale(self) -> float:
        ...
    @property
    def part_spread_rate(self) -> float:
        ...
    @property
    def part_spread_scale(self) -> float:
        ...
    @property
    def particles(self) -> int:
        ...
    @property
    def root_first(self) -> float:
        ...
    @property
    def seed(self) -> int:
        ...
    @property
    def stop_patience(self) -> int:
        ...
    @property
    def stop_tolerance(self) -> float:
        ...
class ApsoOptions:
    """
    APSOPF options: max iterations M = budget / particles.
    """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def to_dict(self) -> dict:
        """
        the options as a dict (keyword arguments that rebuild them)
        """
    @property
    def alpha0(self) -> float:
        ...
    @property
    def beta0(self) -> float:
        ...
    @property
    def budget(self) -> int:
        ...
    @property
    def clamp_fraction(self) -> float:
        ...
    @property
    def crossover_rate(self) -> float:
        ...
    @property
    def dynamics(self) -> typing.Any:
        ...
    @property
    def early_stop(self) -> bool:
        ...
    @property
    def min_iterations(self) -> int:
        ...
    @property
    def neighbours(self) -> int:
        ...
    @property
    def p0_scale(self) -> float:
        ...
    @property
    def part_spread_rate(self) -> float:
        ...
    @property
    def part_spread_scale(self) -> float:
        ...
    @property
    def particles(self) -> int:
        ...
    @property
    def root_first(self) -> float:
        ...
    @property
    def seed(self) -> int:
        ...
    @property
    def stop_patience(self) -> int:
        ...
    @property
    def stop_tolerance(self) -> float:
        ...
class Estimate:
    """
    One frame's result of a tracker.
    """
    def __repr__(self) -> str:
        ...
    @property
    def best_log_likelihood(self) -> float:
        ...
    @property
    def best_per_iteration(self) -> list[float]:
        ...
    @property
    def best_pose(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def betas(self) -> list[float]:
        ...
    @property
    def computed_evaluations(self) -> int:
        """
        of which computed; the rest were exact copies (a PSO particle replaced by a valid one)
        """
    @property
    def ess(self) -> float:
        ...
    @property
    def evaluations(self) -> int:
        """
        likelihood values the search used (its budget)
        """
    @property
    def frame(self) -> int:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def likelihood_seconds(self) -> float:
        ...
    @property
    def log_likelihoods(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def mean_pose(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def particles(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        (N, 31) particles, or personal bests for the PSO variants
        """
    @property
    def seconds(self) -> float:
        ...
    @property
    def shift(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (31,) the motion model's predicted change of the pose this frame (zero-order: zeros)
        """
    @property
    def survival_rates(self) -> list[float]:
        ...
    @property
    def weights(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class Tracker:
    """
    A search strategy over the shared likelihood (PF, APF, PSOPF, APSOPF).
    """
    def initialise(self, pose: typing.Any) -> None:
        """
        one start pose (31,) or particles (N, 31)
        """
    def step(self, observation: Observation) -> Estimate:
        """
        track one frame: sets the likelihood's observation and searches
        """
    @property
    def frame(self) -> int:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def particle_count(self) -> int:
        ...
class PF(Tracker):
    """
    Condensation particle filter (Isard & Blake 1998).
    """
    def __init__(self, likelihood: Likelihood, motion_prior: typing.Any, options: PfOptions = ...) -> None:
        ...
    @property
    def options(self) -> PfOptions:
        ...
class APF(Tracker):
    """
    Annealed particle filter (Deutscher & Reid 2005).
    """
    def __init__(self, likelihood: Likelihood, motion_prior: typing.Any, options: ApfOptions = ...) -> None:
        ...
    @property
    def options(self) -> ApfOptions:
        ...
class PSOPF(Tracker):
    """
    Sequential PSO particle filter (Zhang et al. 2008).
    """
    def __init__(self, likelihood: Likelihood, motion_prior: typing.Any, options: PsoOptions = ...) -> None:
        ...
    @property
    def options(self) -> PsoOptions:
        ...
class APSOPF(Tracker):
    """
    Annealed PSO particle filter (Zhang et al. 2010).
    """
    def __init__(self, likelihood: Likelihood, motion_prior: typing.Any, options: ApsoOptions = ...) -> None:
        ...
    @property
    def options(self) -> ApsoOptions:
        ...
def apf_beta_for_survival(log_likelihoods: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], rate: typing.SupportsFloat | typing.SupportsIndex) -> float:
    ...
def default_pose_parameters() -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    (motion_std, lower, upper) defaults allowing normal human motion
    """
def default_shape() -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    (limbs (10, 4), lengths (18,)) of the built-in adult subject
    """
def hardware_threads() -> int:
    ...
def kernel_level() -> str:
    """
    The instruction-set level of the likelihood kernels chosen for this CPU (x86-64-v2/v3/v4 or portable)
    """
def philox4x32_10(counter: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(4)"], k0: typing.SupportsInt | typing.SupportsIndex, k1: typing.SupportsInt | typing.SupportsIndex) -> typing.Annotated[list[int], "FixedSize(4)"]:
    """
    the raw counter-based generator, for cross-checks
    """
def philox_normals(counter: typing.Annotated[collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex], "FixedSize(4)"], k0: typing.SupportsInt | typing.SupportsIndex, k1: typing.SupportsInt | typing.SupportsIndex, blocks: typing.SupportsInt | typing.SupportsIndex) -> list[float]:
    """
    the standard normals of blocks 0 .. blocks - 1 (block index in counter[3]'s low 16 bits), for cross-checks
    """
def read_grey_bmp(path: str, width: typing.SupportsInt | typing.SupportsIndex, height: typing.SupportsInt | typing.SupportsIndex, threshold: typing.SupportsInt | typing.SupportsIndex = -1) -> tuple:
    """
    The tracking loop's BMP reader (bmp_file.hpp): ("taken", (H, W) uint8 grey image, or 0 / 255 above threshold) or (why not, None) for a file it leaves to the general reader: "unreadable", "another BMP layout", "another size", "truncated".
    """
dof_names: list = ['pelvis rotation x', 'pelvis rotation y', 'pelvis rotation z', 'pelvis x', 'pelvis y', 'pelvis z', 'left hip x', 'left hip y', 'left hip z', 'left knee', 'right hip x', 'right hip y', 'right hip z', 'right knee', 'left clavicle x', 'left clavicle y', 'left shoulder x', 'left shoulder y', 'left shoulder z', 'left elbow', 'right clavicle x', 'right clavicle y', 'right shoulder x', 'right shoulder y', 'right shoulder z', 'right elbow', 'thorax y', 'thorax z', 'head x', 'head y', 'head z']
joint_names: list = ['pelvis', 'thorax', 'left_hip', 'left_knee', 'left_ankle', 'right_hip', 'right_knee', 'right_ankle', 'left_shoulder', 'left_elbow', 'left_wrist', 'right_shoulder', 'right_elbow', 'right_wrist', 'neck', 'head_top']
limb_names: list = ['torso', 'left_thigh', 'left_shin', 'right_thigh', 'right_shin', 'left_upper_arm', 'left_forearm', 'right_upper_arm', 'right_forearm', 'head']
