"""The packed layouts the compiled controller tick reads and writes, each generated from one list.

Every layout is a ``(name, size)`` list in order; :func:`layout` packs it from offset 0 without gaps, and
each name becomes a module constant (a plain ``int``) holding its offset, with ``N_*`` the total size.
:mod:`coadapt_study.control.kernel.tick` imports the constants before any kernel is compiled, so numba freezes
them as compile-time constants; the kernel slices region ``X`` as ``a[X : X + size]`` with the size listed
here (the tests check every slice against its list).

Nested layouts: the configuration vector holds the scalar parameters (``P_*``) at ``C_PARAMS`` and the
task reference parameters (``T_*``) at ``C_TRAJ``; the output vector holds a reference sample (``R_*``)
at ``O_REF``.
"""

from __future__ import annotations

Layout = tuple[tuple[str, int], ...]


def layout(regions: Layout) -> tuple[dict[str, int], int]:
    """Offsets of consecutive regions ``(name, size)`` packed from 0, and the total size.

    Raises ValueError on a repeated name or a size below 1.
    """
    offsets: dict[str, int] = {}
    total = 0
    for name, size in regions:
        if name in offsets:
            raise ValueError(f"layout region {name!r} is listed twice")
        if size < 1:
            raise ValueError(f"layout region {name!r} has size {size}, must be >= 1")
        offsets[name] = total
        total += size
    return offsets, total


#: Layout of the scalar parameters ``cfg[C_PARAMS:]``.
PARAMS: Layout = (
    ("P_K1", 1),  # eq. 7 gains k1..k5
    ("P_K2", 1),
    ("P_K3", 1),
    ("P_K4", 1),
    ("P_K5", 1),
    ("P_ELBOW_MIN", 1),  # lowest elbow height before k5 pushes it up (m)
    ("P_XI0", 1),  # manipulability below which eq. 3 is damped
    ("P_LAM2MAX", 1),  # the largest damping lambda^2 (1/kg)
    ("P_EPOS", 1),  # bound of the position error (m)
    ("P_EROT", 1),  # bound of the orientation error (rad)
    ("P_V2MAX", 1),  # bound of |q_dot|^2 ((rad/s)^2)
    ("P_ELBOW_NV", 1),  # number of joints moving the elbow frame (its ancestors: Jacobian columns 0..n-1)
)
PARAMS_OFFSETS, N_PARAMS = layout(PARAMS)
P_K1 = PARAMS_OFFSETS["P_K1"]
P_K2 = PARAMS_OFFSETS["P_K2"]
P_K3 = PARAMS_OFFSETS["P_K3"]
P_K4 = PARAMS_OFFSETS["P_K4"]
P_K5 = PARAMS_OFFSETS["P_K5"]
P_ELBOW_MIN = PARAMS_OFFSETS["P_ELBOW_MIN"]
P_XI0 = PARAMS_OFFSETS["P_XI0"]
P_LAM2MAX = PARAMS_OFFSETS["P_LAM2MAX"]
P_EPOS = PARAMS_OFFSETS["P_EPOS"]
P_EROT = PARAMS_OFFSETS["P_EROT"]
P_V2MAX = PARAMS_OFFSETS["P_V2MAX"]
P_ELBOW_NV = PARAMS_OFFSETS["P_ELBOW_NV"]


#: Layout of the task reference parameters ``cfg[C_TRAJ:]``.
TRAJECTORY: Layout = (
    ("T_KIND", 1),  # KIND_STATIC, KIND_LINE_Y or KIND_CIRCLE
    ("T_X0", 1),  # start x (m)
    ("T_Y0", 1),  # start y (m)
    ("T_Z", 1),  # reference height (m)
    ("T_OMEGA", 1),  # angular frequency of the path (rad/s)
    ("T_AMP", 1),  # amplitude of the path (m)
    ("T_RAMP", 1),  # speed ramp time (s)
    ("T_FREF", 1),  # reference force (N)
    ("T_FRAMP", 1),  # force ramp time (s)
    ("T_ROT", 9),  # the tool orientation reference, row-major
)
TRAJECTORY_OFFSETS, N_TRAJ = layout(TRAJECTORY)
T_KIND = TRAJECTORY_OFFSETS["T_KIND"]
T_X0 = TRAJECTORY_OFFSETS["T_X0"]
T_Y0 = TRAJECTORY_OFFSETS["T_Y0"]
T_Z = TRAJECTORY_OFFSETS["T_Z"]
T_OMEGA = TRAJECTORY_OFFSETS["T_OMEGA"]
T_AMP = TRAJECTORY_OFFSETS["T_AMP"]
T_RAMP = TRAJECTORY_OFFSETS["T_RAMP"]
T_FREF = TRAJECTORY_OFFSETS["T_FREF"]
T_FRAMP = TRAJECTORY_OFFSETS["T_FRAMP"]
T_ROT = TRAJECTORY_OFFSETS["T_ROT"]


#: Layout of a reference sample (float64).
REFERENCE: Layout = (
    ("R_POS", 3),  # position (m)
    ("R_VEL", 3),  # velocity (m/s)
    ("R_ACC", 3),  # acceleration (m/s^2)
    ("R_ROT", 9),  # rotation, row-major
    ("R_FORCE", 1),  # reference contact force (N)
)
REFERENCE_OFFSETS, N_REF = layout(REFERENCE)
R_POS = REFERENCE_OFFSETS["R_POS"]
R_VEL = REFERENCE_OFFSETS["R_VEL"]
R_ACC = REFERENCE_OFFSETS["R_ACC"]
R_ROT = REFERENCE_OFFSETS["R_ROT"]
R_FORCE = REFERENCE_OFFSETS["R_FORCE"]


#: Layout of the static configuration vector ``cfg`` (float64), written by the controller.
CONFIG: Layout = (
    ("C_KP", 6),  # K_p of eq. 2, the diagonal (1/s^2)
    ("C_KD", 6),  # K_d, the diagonal (1/s)
    ("C_W", 7),  # eq. 7's weights W
    ("C_TAUMAX", 7),  # torque limits (N m)
    ("C_QMID", 7),  # joint range middles (rad)
    ("C_QRANGE2", 7),  # joint ranges squared (rad^2)
    ("C_TAUEXTRA", 7),  # extra joint torque added to tau_nl (N m)
    ("C_PARAMS", N_PARAMS),  # scalar parameters (layout P_*)
    ("C_TIP_T", 3),  # tip placement in the flange joint's frame: translation (m)
    ("C_TIP_R", 9),  # ... and rotation, row-major
    ("C_ELBOW_T", 3),  # elbow frame translation in its parent joint's frame (m)
    ("C_TRAJ", N_TRAJ),  # task reference parameters (layout T_*)
)
CONFIG_OFFSETS, N_CFG = layout(CONFIG)
C_KP = CONFIG_OFFSETS["C_KP"]
C_KD = CONFIG_OFFSETS["C_KD"]
C_W = CONFIG_OFFSETS["C_W"]
C_TAUMAX = CONFIG_OFFSETS["C_TAUMAX"]
C_QMID = CONFIG_OFFSETS["C_QMID"]
C_QRANGE2 = CONFIG_OFFSETS["C_QRANGE2"]
C_TAUEXTRA = CONFIG_OFFSETS["C_TAUEXTRA"]
C_PARAMS = CONFIG_OFFSETS["C_PARAMS"]
C_TIP_T = CONFIG_OFFSETS["C_TIP_T"]
C_TIP_R = CONFIG_OFFSETS["C_TIP_R"]
C_ELBOW_T = CONFIG_OFFSETS["C_ELBOW_T"]
C_TRAJ = CONFIG_OFFSETS["C_TRAJ"]


#: Layout of the output vector ``out`` (float64): results of the tick and its reference sample.
OUTPUT: Layout = (
    ("O_TAU", 7),  # the commanded torque, saturated (N m)
    ("O_TAURAW", 7),  # ... before saturation (N m)
    ("O_FTSK", 6),  # task wrench Lambda u (N, N m)
    ("O_FCMD", 6),  # commanded wrench F_tsk + F_ext (N, N m)
    ("O_E", 6),  # pose error, bounded (m, rad)
    ("O_SAT", 7),  # 1 where a joint saturated
    ("O_J", 42),  # the tip Jacobian, LOCAL_WORLD_ALIGNED (6x7, row-major)
    ("O_SCALE", 1),  # factor applied to tau - g by the saturation (1 = none)
    ("O_XI", 1),  # manipulability sqrt(det(J J^T))
    ("O_LAM2", 1),  # damping lambda^2 added to eq. 3 (1/kg)
    ("O_TIP", 3),  # tip position (m)
    ("O_DJV", 6),  # J_dot q_dot of the tip (LOCAL_WORLD_ALIGNED; m/s^2, rad/s^2)
    ("O_TAUNL", 7),  # eq. 7 null-space torque tau_nl before the projection N_p (N m)
    ("O_REF", N_REF),  # the reference sample the tick used (layout R_*)
)
OUTPUT_OFFSETS, N_OUT = layout(OUTPUT)
O_TAU = OUTPUT_OFFSETS["O_TAU"]
O_TAURAW = OUTPUT_OFFSETS["O_TAURAW"]
O_FTSK = OUTPUT_OFFSETS["O_FTSK"]
O_FCMD = OUTPUT_OFFSETS["O_FCMD"]
O_E = OUTPUT_OFFSETS["O_E"]
O_SAT = OUTPUT_OFFSETS["O_SAT"]
O_J = OUTPUT_OFFSETS["O_J"]
O_SCALE = OUTPUT_OFFSETS["O_SCALE"]
O_XI = OUTPUT_OFFSETS["O_XI"]
O_LAM2 = OUTPUT_OFFSETS["O_LAM2"]
O_TIP = OUTPUT_OFFSETS["O_TIP"]
O_DJV = OUTPUT_OFFSETS["O_DJV"]
O_TAUNL = OUTPUT_OFFSETS["O_TAUNL"]
O_REF = OUTPUT_OFFSETS["O_REF"]


#: Layout of the address table ``io`` (int64): where the tick reads and writes, one address each.
IO: Layout = (
    ("IO_Q", 1),  # joint positions q (7)
    ("IO_V", 1),  # joint velocities q_dot (7)
    ("IO_J", 1),  # Pinocchio's WORLD joint Jacobian (6x7)
    ("IO_M", 1),  # the mass matrix M (7x7)
    ("IO_NLE", 1),  # C q_dot + g (7)
    ("IO_G", 1),  # g (7)
    ("IO_P_FLANGE", 1),  # flange joint placement: translation (3)
    ("IO_R_FLANGE", 1),  # ... rotation (3x3)
    ("IO_P_ELBOWJ", 1),  # the elbow frame's parent joint: translation (3)
    ("IO_R_ELBOWJ", 1),  # ... rotation (3x3)
    ("IO_FEXT", 1),  # external wrench command F_ext (6; N, N m)
    ("IO_TAU_DST", 1),  # where to copy tau as well (e.g. MuJoCo's qfrc_applied); 0 = nowhere
    ("IO_REF_MODE", 1),  # REF_FROM_TRAJECTORY: evaluate the reference at t; REF_GIVEN: read out[O_REF:]
    ("IO_WS", 1),  # scratch workspace (N_WS floats)
)
IO_OFFSETS, N_IO = layout(IO)
IO_Q = IO_OFFSETS["IO_Q"]
IO_V = IO_OFFSETS["IO_V"]
IO_J = IO_OFFSETS["IO_J"]
IO_M = IO_OFFSETS["IO_M"]
IO_NLE = IO_OFFSETS["IO_NLE"]
IO_G = IO_OFFSETS["IO_G"]
IO_P_FLANGE = IO_OFFSETS["IO_P_FLANGE"]
IO_R_FLANGE = IO_OFFSETS["IO_R_FLANGE"]
IO_P_ELBOWJ = IO_OFFSETS["IO_P_ELBOWJ"]
IO_R_ELBOWJ = IO_OFFSETS["IO_R_ELBOWJ"]
IO_FEXT = IO_OFFSETS["IO_FEXT"]
IO_TAU_DST = IO_OFFSETS["IO_TAU_DST"]
IO_REF_MODE = IO_OFFSETS["IO_REF_MODE"]
IO_WS = IO_OFFSETS["IO_WS"]


#: Layout of the scratch workspace ``ws`` (float64): the tick's temporaries, so it never allocates.
WORKSPACE: Layout = (
    ("W_LM", 49),  # Cholesky factor of M (7x7)
    ("W_MS", 49),  # M's lower triangle (7x7)
    ("W_TIP_ROT", 9),  # tip rotation (3x3)
    ("W_VT", 6),  # tip twist J v
    ("W_VB", 6),  # spatial velocity of body j
    ("W_SJ", 6),  # joint j's unit twist (Jacobian column)
    ("W_DS", 6),  # its time derivative / a cross product
    ("W_RERR", 9),  # R_ref R^T (3x3)
    ("W_ROT", 3),  # orientation error log(R_ref R^T)
    ("W_ACC", 6),  # commanded acceleration
    ("W_JMINV", 42),  # J M^-1 (6x7)
    ("W_ROW", 7),  # right-hand side of a solve with M
    ("W_SOL", 7),  # its solution
    ("W_LINV", 36),  # J M^-1 J^T (+ damping) (6x6)
    ("W_JJT", 36),  # Jw Jw^T (6x6)
    ("W_LJ", 36),  # its Cholesky factor
    ("W_LL", 36),  # Cholesky factor of Lambda^-1
    ("W_U", 6),  # a + A c - dJ v
    ("W_TAU_TSK", 7),  # J^T F_cmd
    ("W_COL", 6),  # (Jw Jw^T)^-1 S_j
    ("W_FSUM", 6),  # suffix sum of force cross products (the manipulability gradient)
    ("W_Y", 6),  # J M^-1 tau_nl
    ("W_Z", 6),  # Lambda y
)
WORKSPACE_OFFSETS, N_WS = layout(WORKSPACE)
W_LM = WORKSPACE_OFFSETS["W_LM"]
W_MS = WORKSPACE_OFFSETS["W_MS"]
W_TIP_ROT = WORKSPACE_OFFSETS["W_TIP_ROT"]
W_VT = WORKSPACE_OFFSETS["W_VT"]
W_VB = WORKSPACE_OFFSETS["W_VB"]
W_SJ = WORKSPACE_OFFSETS["W_SJ"]
W_DS = WORKSPACE_OFFSETS["W_DS"]
W_RERR = WORKSPACE_OFFSETS["W_RERR"]
W_ROT = WORKSPACE_OFFSETS["W_ROT"]
W_ACC = WORKSPACE_OFFSETS["W_ACC"]
W_JMINV = WORKSPACE_OFFSETS["W_JMINV"]
W_ROW = WORKSPACE_OFFSETS["W_ROW"]
W_SOL = WORKSPACE_OFFSETS["W_SOL"]
W_LINV = WORKSPACE_OFFSETS["W_LINV"]
W_JJT = WORKSPACE_OFFSETS["W_JJT"]
W_LJ = WORKSPACE_OFFSETS["W_LJ"]
W_LL = WORKSPACE_OFFSETS["W_LL"]
W_U = WORKSPACE_OFFSETS["W_U"]
W_TAU_TSK = WORKSPACE_OFFSETS["W_TAU_TSK"]
W_COL = WORKSPACE_OFFSETS["W_COL"]
W_FSUM = WORKSPACE_OFFSETS["W_FSUM"]
W_Y = WORKSPACE_OFFSETS["W_Y"]
W_Z = WORKSPACE_OFFSETS["W_Z"]

#: Values of ``cfg[C_TRAJ + T_KIND]``: the shape of the task path.
KIND_STATIC, KIND_LINE_Y, KIND_CIRCLE = 0.0, 1.0, 2.0
#: Values of ``io[IO_REF_MODE]``.
REF_GIVEN, REF_FROM_TRAJECTORY = 0, 1

#: Every layout by name (for the tests and for readers of the packed vectors).
LAYOUTS: dict[str, Layout] = {
    "PARAMS": PARAMS,
    "TRAJECTORY": TRAJECTORY,
    "REFERENCE": REFERENCE,
    "CONFIG": CONFIG,
    "OUTPUT": OUTPUT,
    "IO": IO,
    "WORKSPACE": WORKSPACE,
}
