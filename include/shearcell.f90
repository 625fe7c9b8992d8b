! shearcell.f90: Fortran 2008 interface to the shearcell C ABI (include/shearcell.h).
!
!   use shearcell
!
! - bind(c) derived types mirror the C structs field by field (uint32_t fields are
!   integer(c_int32_t): Fortran has no unsigned kinds; the values used fit).
! - Every C function has an interface with the same name. Handles are type(c_ptr) passed by
!   value; scalars and ShearcellVec3 vectors are passed by value; other structs and arrays by
!   reference. Arguments that the C ABI accepts as NULL are `optional` (absent = NULL).
! - Every function that can fail returns an integer(c_int32_t) status, SHEARCELL_STATUS_OK (0)
!   on success. The getters that cannot fail return their value, as in C: shearcell_version,
!   shearcell_contact_law_paper, shearcell_contact_law_peer_scene, shearcell_cell_def_default,
!   shearcell_sphere_def_default and shearcell_polyhedron_def_default a bind(c) derived type
!   (def = shearcell_cell_def_default()), shearcell_status_string a type(c_ptr).
! - Matrices are 9 doubles in row-major order, as in C: sigma_ij is stress(3*(i-1) + j) with
!   1-based i, j (equivalently transpose(reshape(stress, [3, 3]))).
! - Units are SI; stresses and strain rates compression positive; imposed gradients
!   tension positive (see docs/c-api.md).
!
! Helpers (module procedures, not part of the C ABI): shearcell_status_text,
! shearcell_message_text, shearcell_last_error_text return Fortran strings.
!
! Compile: gfortran -c -J <moddir> include/shearcell.f90
! Link:    gfortran prog.f90 -I <moddir> shearcell.o libshearcell.a -lm -lpthread -ldl
module shearcell
  use, intrinsic :: iso_c_binding
  implicit none

  ! ----- constants (#define in the header) ---------------------------------------------------
  integer(c_size_t), parameter :: SHEARCELL_MESSAGE_CAPACITY = 256_c_size_t
  integer(c_int32_t), parameter :: SHEARCELL_SHAPE_SPHERE = 0
  integer(c_size_t), parameter :: SHEARCELL_MAX_PARTICLES = 67108864_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_MAX_PAIRS = 2147483648_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_MAX_SHAPES = 65536_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_MAX_STEPS_PER_CALL = 2147483647_c_size_t
  integer(c_int32_t), parameter :: SHEARCELL_NO_WALL = 4
  integer(c_size_t), parameter :: SHEARCELL_MAX_SHAPE_POINTS = 64_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_MAX_SHAPE_VERTICES = 32_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_MAX_THREADS = 1024_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_MAX_CONTINUUM_CELLS = 16777216_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_SPHERE_HISTORY_DOUBLES = 7_c_size_t
  integer(c_size_t), parameter :: SHEARCELL_SHAPE_HISTORY_DOUBLES = 25_c_size_t

  ! ----- ShearcellStatus ---------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_OK = 0
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_NULL_POINTER = 1
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_MISALIGNED = 2
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_NOT_FINITE = 3
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_OUT_OF_RANGE = 4
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_CAPACITY_EXCEEDED = 5
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_UNSTABLE_TIME_STEP = 6
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_NUMERICAL_INSTABILITY = 7
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_DEGENERATE_SHAPE = 8
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_ILL_CONDITIONED = 9
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_BUFFER_TOO_SMALL = 10
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_WRONG_BUFFER_SIZE = 11
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_NO_SUCH_OBJECT = 12
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_BAD_SNAPSHOT = 13
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_INVALID_STATE = 14
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_OUT_OF_MEMORY = 15
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_BUSY = 16
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_POISONED = 17
  integer(c_int32_t), parameter :: SHEARCELL_STATUS_PANIC = 18

  ! ----- ShearcellWall -----------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_WALL_BOTTOM = 0
  integer(c_int32_t), parameter :: SHEARCELL_WALL_TOP = 1
  integer(c_int32_t), parameter :: SHEARCELL_WALL_FRONT = 2
  integer(c_int32_t), parameter :: SHEARCELL_WALL_BACK = 3

  ! ----- ShearcellWallControl ----------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_WALL_CONTROL_KINEMATIC = 0
  integer(c_int32_t), parameter :: SHEARCELL_WALL_CONTROL_LOAD = 1

  ! ----- ShearcellDamping --------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_DAMPING_RESTITUTION = 0
  integer(c_int32_t), parameter :: SHEARCELL_DAMPING_RATE = 1

  ! ----- ShearcellScenario -------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_SCENARIO_SPHERES_DENSE = 0
  integer(c_int32_t), parameter :: SHEARCELL_SCENARIO_SPHERES_LOOSE = 1
  integer(c_int32_t), parameter :: SHEARCELL_SCENARIO_MIX_DENSE = 2
  integer(c_int32_t), parameter :: SHEARCELL_SCENARIO_MIX_LOOSE = 3

  ! ----- ShearcellStage ----------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_STAGE_APPROACH = 0
  integer(c_int32_t), parameter :: SHEARCELL_STAGE_COMPRESSION = 1
  integer(c_int32_t), parameter :: SHEARCELL_STAGE_SHEAR = 2

  ! ----- ShearcellManifold -------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_MANIFOLD_SINGLE_POINT = 0
  integer(c_int32_t), parameter :: SHEARCELL_MANIFOLD_MULTI_POINT = 1

  ! ----- ShearcellShapeKind ------------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_SHAPE_KIND_TETRAHEDRON = 0
  integer(c_int32_t), parameter :: SHEARCELL_SHAPE_KIND_OCTAHEDRON = 1
  integer(c_int32_t), parameter :: SHEARCELL_SHAPE_KIND_CUBE = 2

  ! ----- ShearcellContinuumCase -------------------------------------------------------------
  integer(c_int32_t), parameter :: SHEARCELL_CONTINUUM_CASE_DENSE = 0
  integer(c_int32_t), parameter :: SHEARCELL_CONTINUUM_CASE_LOOSE = 1

  ! ----- structs -----------------------------------------------------------------------------
  type, bind(c) :: ShearcellContactLaw
    real(c_double) :: normal_stiffness
    real(c_double) :: tangential_stiffness_ratio
    integer(c_int32_t) :: damping_kind
    real(c_double) :: damping_value
    integer(c_int32_t) :: wall_damping_kind
    real(c_double) :: wall_damping_value
    real(c_double) :: tangential_damping
    real(c_double) :: friction
    real(c_double) :: wall_friction
    real(c_double) :: side_wall_friction
    real(c_double) :: rolling_friction
    real(c_double) :: rolling_damping_ratio
    integer(c_int32_t) :: clip_normal_force
  end type ShearcellContactLaw

  type, bind(c) :: ShearcellMessage
    character(kind=c_char) :: text(SHEARCELL_MESSAGE_CAPACITY)
  end type ShearcellMessage

  type, bind(c) :: ShearcellVersion
    integer(c_int32_t) :: major
    integer(c_int32_t) :: minor
    integer(c_int32_t) :: patch
    integer(c_int32_t) :: kernel_snapshot_format
    integer(c_int32_t) :: snapshot_format
  end type ShearcellVersion

  type, bind(c) :: ShearcellVec3
    real(c_double) :: x
    real(c_double) :: y
    real(c_double) :: z
  end type ShearcellVec3

  type, bind(c) :: ShearcellCellDef
    real(c_double) :: length_x
    real(c_double) :: length_y
    real(c_double) :: bottom_z
    real(c_double) :: top_z
    type(ShearcellContactLaw) :: law
    real(c_double) :: skin
    real(c_double) :: time_step
    real(c_double) :: gravity(3)
    integer(c_int32_t) :: side_walls
    integer(c_int32_t) :: manifold
  end type ShearcellCellDef

  type, bind(c) :: ShearcellCapacity
    integer(c_size_t) :: particles
    integer(c_size_t) :: sphere_pairs
    integer(c_size_t) :: shape_pairs
    integer(c_size_t) :: wall_contacts
    integer(c_size_t) :: bins
    integer(c_size_t) :: shapes
  end type ShearcellCapacity

  type, bind(c) :: ShearcellSphereDef
    real(c_double) :: position(3)
    real(c_double) :: radius
    real(c_double) :: density
    real(c_double) :: velocity(3)
    real(c_double) :: angular_velocity(3)
  end type ShearcellSphereDef

  type, bind(c) :: ShearcellPolyhedronDef
    integer(c_int32_t) :: shape
    real(c_double) :: position(3)
    real(c_double) :: orientation(4)
    real(c_double) :: density
    real(c_double) :: velocity(3)
    real(c_double) :: angular_velocity(3)
  end type ShearcellPolyhedronDef

  type, bind(c) :: ShearcellBodyFrame
    real(c_double) :: translation(3)
    real(c_double) :: rotation(4)
  end type ShearcellBodyFrame

  type, bind(c) :: ShearcellShapeInfo
    real(c_double) :: volume
    real(c_double) :: core_volume
    real(c_double) :: core_area
    real(c_double) :: core_mean_curvature
    real(c_double) :: rounding
    real(c_double) :: core_radius
    real(c_double) :: bounding_radius
    real(c_double) :: equivalent_sphere_diameter
    real(c_double) :: unit_principal_inertia(3)
    integer(c_size_t) :: vertex_count
    integer(c_size_t) :: face_count
    integer(c_size_t) :: edge_count
  end type ShearcellShapeInfo

  ! A host's threads (shearcell_cell_step_parallel): run is c_funloc of a bind(c) subroutine
  ! run(user, count, task, task_ctx) with user, task_ctx type(c_ptr), value; count
  ! integer(c_size_t), value; task type(c_funptr), value, to be called (via
  ! c_f_procpointer) as task(task_ctx, k) for every k in 0 .. count-1.
  type, bind(c) :: ShearcellParallelFor
    type(c_funptr) :: run
    integer(c_size_t) :: threads
    type(c_ptr) :: user
  end type ShearcellParallelFor

  type, bind(c) :: ShearcellContinuumParams
    integer(c_size_t) :: columns
    integer(c_size_t) :: rows
    real(c_double) :: cell_size
    integer(c_size_t) :: boundary_rows
    real(c_double) :: external_load
    real(c_double) :: shear_rate
    real(c_double) :: shear_start
    integer(c_int32_t) :: mass_flux
    real(c_double) :: youngs_modulus
    real(c_double) :: poisson_ratio
    real(c_double) :: cohesion
    real(c_double) :: solid_density
    real(c_double) :: friction
    real(c_double) :: friction_slope
    real(c_double) :: friction_min
    real(c_double) :: friction_max
    real(c_double) :: damping_factor
    real(c_double) :: damping_time
    real(c_double) :: n_str
    real(c_double) :: chi_x
    real(c_double) :: chi_z
    real(c_double) :: eta0
    real(c_double) :: eta_c
    real(c_double) :: k0
    real(c_double) :: initial_sigma_zz
    real(c_double) :: theta
    real(c_double) :: tolerance
    integer(c_int32_t) :: max_iterations
  end type ShearcellContinuumParams

  type, bind(c) :: ShearcellContinuumMeasurement
    real(c_double) :: time
    real(c_double) :: nominal_shear_strain
    real(c_double) :: sigma_xx
    real(c_double) :: sigma_zz
    real(c_double) :: sigma_xz
    real(c_double) :: static_sigma_xx
    real(c_double) :: static_sigma_zz
    real(c_double) :: static_sigma_xz
    real(c_double) :: strain_rate_xx
    real(c_double) :: strain_rate_zz
    real(c_double) :: strain_rate_xz
    real(c_double) :: stress_ratio
    integer(c_int32_t) :: stress_ratio_valid
    real(c_double) :: lateral_ratio
    integer(c_int32_t) :: lateral_ratio_valid
    real(c_double) :: principal_stress_angle_deg
    integer(c_int32_t) :: principal_stress_angle_valid
    real(c_double) :: principal_strain_rate_angle_deg
    integer(c_int32_t) :: principal_strain_rate_angle_valid
    real(c_double) :: eta
    real(c_double) :: mass
    real(c_double) :: sample_mass
  end type ShearcellContinuumMeasurement

  type, bind(c) :: ShearcellContinuumRow
    real(c_double) :: z
    real(c_double) :: eta
    real(c_double) :: u_x
    real(c_double) :: u_z
    real(c_double) :: sigma_xx
    real(c_double) :: sigma_zz
    real(c_double) :: sigma_xz
    real(c_double) :: strain_xx
    real(c_double) :: strain_zz
    real(c_double) :: strain_xz
  end type ShearcellContinuumRow

  type, bind(c) :: ShearcellContinuumInfo
    real(c_double) :: time
    integer(c_int64_t) :: steps
    real(c_double) :: driven_speed
    real(c_double) :: explicit_time_step_limit
    integer(c_int32_t) :: last_iterations
    real(c_double) :: last_residual
    real(c_double) :: last_theta
    type(ShearcellContinuumParams) :: params
  end type ShearcellContinuumInfo

  type, bind(c) :: ShearcellSampleDef
    integer(c_int32_t) :: scenario
    integer(c_size_t) :: particles
    real(c_double) :: cell_length
    integer(c_int64_t) :: seed
    real(c_double) :: size_spread
    real(c_double) :: initial_solid_fraction
    real(c_double) :: density
    real(c_double) :: skin_fraction
    real(c_double) :: time_step_fraction
    type(ShearcellContactLaw) :: law
  end type ShearcellSampleDef

  type, bind(c) :: ShearcellProtocol
    real(c_double) :: preparation_stress
    real(c_double) :: shear_stress
    real(c_double) :: load_change_time
    real(c_double) :: friction_start_time
    real(c_double) :: shear_start_time
    real(c_double) :: shear_rate
    real(c_double) :: approach_velocity
    real(c_double) :: wall_mass_ratio
    type(ShearcellContactLaw) :: law
  end type ShearcellProtocol

  type, bind(c) :: ShearcellProtocolState
    integer(c_int32_t) :: active
    integer(c_int32_t) :: stage
    integer(c_int32_t) :: k0_valid
    real(c_double) :: k0
    real(c_double) :: wall_mass
    real(c_double) :: applied_stress
    type(ShearcellProtocol) :: protocol
  end type ShearcellProtocolState

  type, bind(c) :: ShearcellRegion
    real(c_double) :: center(3)
    real(c_double) :: radius
  end type ShearcellRegion

  type, bind(c) :: ShearcellWallState
    real(c_double) :: normal(3)
    real(c_double) :: position
    real(c_double) :: velocity(3)
    real(c_double) :: force(3)
    real(c_double) :: displacement(3)
    integer(c_int32_t) :: control
    real(c_double) :: mass
    real(c_double) :: load
    integer(c_int32_t) :: enabled
  end type ShearcellWallState

  type, bind(c) :: ShearcellCellInfo
    integer(c_size_t) :: particles
    type(ShearcellCapacity) :: capacity
    real(c_double) :: time
    integer(c_int64_t) :: steps
    real(c_double) :: time_step
    real(c_double) :: stable_time_step
    real(c_double) :: contact_time
    real(c_double) :: length_x
    real(c_double) :: length_y
    real(c_double) :: bottom_z
    real(c_double) :: top_z
    real(c_double) :: gap
    real(c_double) :: skin
    real(c_double) :: gravity(3)
    integer(c_int64_t) :: neighbour_builds
    integer(c_size_t) :: pair_contacts
    integer(c_size_t) :: wall_contacts
    real(c_double) :: max_overlap_ratio
    integer(c_int32_t) :: rebuilt
    real(c_double) :: kinetic_energy
    integer(c_int32_t) :: velocity_gradient_imposed
    integer(c_int32_t) :: protocol_active
  end type ShearcellCellInfo

  type, bind(c) :: ShearcellContact
    integer(c_size_t) :: particle
    integer(c_size_t) :: other
    integer(c_int32_t) :: wall
    real(c_double) :: point(3)
    real(c_double) :: normal(3)
    real(c_double) :: overlap
    real(c_double) :: normal_force
    real(c_double) :: tangential_force(3)
  end type ShearcellContact

  type, bind(c) :: ShearcellMeasurement
    real(c_double) :: time
    real(c_double) :: stress(9)
    real(c_double) :: strain_rate(9)
    integer(c_int32_t) :: strain_rate_valid
    integer(c_size_t) :: particles_in_region
    real(c_double) :: solid_fraction_region
    real(c_double) :: solid_fraction_cell
    real(c_double) :: angle_stress_deg
    integer(c_int32_t) :: angle_stress_valid
    real(c_double) :: angle_strain_rate_deg
    integer(c_int32_t) :: angle_strain_rate_valid
    real(c_double) :: mean_stress
    real(c_double) :: ratio_xx_zz
    real(c_double) :: ratio_yy_zz
    real(c_double) :: ratio_xz_zz
    integer(c_int32_t) :: ratios_valid
    real(c_double) :: inertial_number
    integer(c_int32_t) :: inertial_number_valid
    real(c_double) :: shear_rate
    real(c_double) :: wall_sigma_top
    real(c_double) :: wall_sigma_bottom
    real(c_double) :: wall_tau_top
    real(c_double) :: wall_tau_bottom
    real(c_double) :: contacts_per_particle
    real(c_double) :: mean_overlap_ratio
    real(c_double) :: max_overlap_ratio
    real(c_double) :: kinetic_energy
    real(c_double) :: gap
  end type ShearcellMeasurement

  ! ----- functions ---------------------------------------------------------------------------
  ! ----- the per-pair contact (shearcell_pair_*) ---------------------------------------------
  type, bind(c) :: ShearcellPairBody
    real(c_double) :: position(3)
    real(c_double) :: orientation(4)
    real(c_double) :: velocity(3)
    real(c_double) :: angular_velocity(3)
    real(c_double) :: half_velocity(3)
    real(c_double) :: half_angular_velocity(3)
    real(c_double) :: radius
    real(c_double) :: mass
    real(c_double) :: inertia(3)
  end type ShearcellPairBody

  type, bind(c) :: ShearcellPairWall
    real(c_double) :: normal(3)
    real(c_double) :: offset
    real(c_double) :: velocity(3)
    real(c_double) :: half_velocity(3)
    integer(c_int32_t) :: wall
  end type ShearcellPairWall

  type, bind(c) :: ShearcellSphereHistory
    real(c_double) :: tangential(3)
    real(c_double) :: rolling_torque(3)
    real(c_double) :: touching
  end type ShearcellSphereHistory

  type, bind(c) :: ShearcellShapeHistory
    real(c_double) :: words(SHEARCELL_SHAPE_HISTORY_DOUBLES)
  end type ShearcellShapeHistory

  type, bind(c) :: ShearcellPairForce
    real(c_double) :: force(3)
    real(c_double) :: torque_a(3)
    real(c_double) :: torque_b(3)
    real(c_double) :: overlap
    integer(c_int32_t) :: points
    integer(c_int32_t) :: touching
  end type ShearcellPairForce

  interface

    function shearcell_status_string(status) bind(c, name="shearcell_status_string") result(text)
      import :: c_int32_t, c_ptr
      integer(c_int32_t), value :: status
      type(c_ptr) :: text
    end function

    function shearcell_version() bind(c, name="shearcell_version") result(version)
      import :: ShearcellVersion
      type(ShearcellVersion) :: version
    end function

    function shearcell_set_quiet_panics(quiet) bind(c, name="shearcell_set_quiet_panics") result(status)
      import :: c_int32_t
      integer(c_int32_t), value :: quiet
      integer(c_int32_t) :: status
    end function

    function shearcell_contact_law_paper() bind(c, name="shearcell_contact_law_paper") result(law)
      import :: ShearcellContactLaw
      type(ShearcellContactLaw) :: law
    end function

    function shearcell_contact_law_peer_scene() bind(c, name="shearcell_contact_law_peer_scene") &
        result(law)
      import :: ShearcellContactLaw
      type(ShearcellContactLaw) :: law
    end function

    function shearcell_cell_def_default() bind(c, name="shearcell_cell_def_default") result(def)
      import :: ShearcellCellDef
      type(ShearcellCellDef) :: def
    end function

    function shearcell_sphere_def_default() bind(c, name="shearcell_sphere_def_default") result(def)
      import :: ShearcellSphereDef
      type(ShearcellSphereDef) :: def
    end function

    function shearcell_capacity_spheres(particles, out) bind(c, name="shearcell_capacity_spheres") &
        result(status)
      import :: c_int32_t, c_size_t, ShearcellCapacity
      integer(c_size_t), value :: particles
      type(ShearcellCapacity), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_sample_def_default(scenario_id, out) bind(c, name="shearcell_sample_def_default") &
        result(status)
      import :: c_int32_t, ShearcellSampleDef
      integer(c_int32_t), value :: scenario_id
      type(ShearcellSampleDef), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_sample_scaled(scenario_id, particles, out) bind(c, name="shearcell_sample_scaled") &
        result(status)
      import :: c_int32_t, c_size_t, ShearcellSampleDef
      integer(c_int32_t), value :: scenario_id
      integer(c_size_t), value :: particles
      type(ShearcellSampleDef), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_protocol_default(sample, out) bind(c, name="shearcell_protocol_default") &
        result(status)
      import :: c_int32_t, ShearcellSampleDef, ShearcellProtocol
      type(ShearcellSampleDef), intent(in) :: sample
      type(ShearcellProtocol), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_create(def, capacity, out_cell, message) bind(c, name="shearcell_cell_create") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellCellDef, ShearcellCapacity, ShearcellMessage
      type(ShearcellCellDef), intent(in) :: def
      type(ShearcellCapacity), intent(in) :: capacity
      type(c_ptr), intent(out) :: out_cell
      type(ShearcellMessage), intent(out), optional :: message
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_create_scenario(sample, protocol, out_cell, message) &
        bind(c, name="shearcell_cell_create_scenario") result(status)
      import :: c_int32_t, c_ptr, ShearcellSampleDef, ShearcellProtocol, ShearcellMessage
      type(ShearcellSampleDef), intent(in) :: sample
      type(ShearcellProtocol), intent(in), optional :: protocol
      type(c_ptr), intent(out) :: out_cell
      type(ShearcellMessage), intent(out), optional :: message
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_destroy(cell) bind(c, name="shearcell_cell_destroy") result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: cell
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_last_error(cell, buffer, length, written) bind(c, name="shearcell_cell_last_error") &
        result(status)
      import :: c_int32_t, c_ptr, c_char, c_size_t
      type(c_ptr), value :: cell
      character(kind=c_char), intent(out) :: buffer(*)
      integer(c_size_t), value :: length
      integer(c_size_t), intent(out) :: written
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_add_sphere(cell, def, index) bind(c, name="shearcell_cell_add_sphere") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellSphereDef
      type(c_ptr), value :: cell
      type(ShearcellSphereDef), intent(in) :: def
      integer(c_size_t), intent(out) :: index
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_particle_velocity(cell, index, velocity, angular_velocity) &
        bind(c, name="shearcell_cell_set_particle_velocity") result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellVec3
      type(c_ptr), value :: cell
      integer(c_size_t), value :: index
      type(ShearcellVec3), value :: velocity
      type(ShearcellVec3), value :: angular_velocity
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_particle_position(cell, index, position) &
        bind(c, name="shearcell_cell_set_particle_position") result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellVec3
      type(c_ptr), value :: cell
      integer(c_size_t), value :: index
      type(ShearcellVec3), value :: position
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_particle_orientation(cell, index, orientation) &
        bind(c, name="shearcell_cell_set_particle_orientation") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      integer(c_size_t), value :: index
      real(c_double), intent(in) :: orientation(4)
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_remove_particle(cell, index) bind(c, name="shearcell_cell_remove_particle") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), value :: index
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_protocol_start(cell, protocol) bind(c, name="shearcell_cell_protocol_start") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellProtocol
      type(c_ptr), value :: cell
      type(ShearcellProtocol), intent(in) :: protocol
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_protocol_step(cell, count, steps_done) bind(c, name="shearcell_cell_protocol_step") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), value :: count
      integer(c_size_t), intent(out), optional :: steps_done
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_protocol_state(cell, out) bind(c, name="shearcell_cell_protocol_state") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellProtocolState
      type(c_ptr), value :: cell
      type(ShearcellProtocolState), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_protocol_record_k0(cell, k0) bind(c, name="shearcell_cell_protocol_record_k0") &
        result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), value :: k0
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_step(cell, count, steps_done) bind(c, name="shearcell_cell_step") result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), value :: count
      integer(c_size_t), intent(out), optional :: steps_done
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_wall_velocity(cell, wall, velocity) bind(c, name="shearcell_cell_set_wall_velocity") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellVec3
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: wall
      type(ShearcellVec3), value :: velocity
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_wall_load(cell, wall, mass, load) bind(c, name="shearcell_cell_set_wall_load") &
        result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: wall
      real(c_double), value :: mass
      real(c_double), value :: load
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_wall_kinematic(cell, wall) bind(c, name="shearcell_cell_set_wall_kinematic") &
        result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: wall
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_wall_enabled(cell, wall, enabled) bind(c, name="shearcell_cell_set_wall_enabled") &
        result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: wall
      integer(c_int32_t), value :: enabled
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_wall_state(cell, wall, out) bind(c, name="shearcell_cell_wall_state") result(status)
      import :: c_int32_t, c_ptr, ShearcellWallState
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: wall
      type(ShearcellWallState), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_law(cell, out) bind(c, name="shearcell_cell_law") result(status)
      import :: c_int32_t, c_ptr, ShearcellContactLaw
      type(c_ptr), value :: cell
      type(ShearcellContactLaw), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_law(cell, law) bind(c, name="shearcell_cell_set_law") result(status)
      import :: c_int32_t, c_ptr, ShearcellContactLaw
      type(c_ptr), value :: cell
      type(ShearcellContactLaw), intent(in) :: law
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_friction(cell, particle, wall, side_wall) bind(c, name="shearcell_cell_set_friction") &
        result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), value :: particle
      real(c_double), value :: wall
      real(c_double), value :: side_wall
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_time_step(cell, out) bind(c, name="shearcell_cell_time_step") result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_stable_time_step(cell, out) bind(c, name="shearcell_cell_stable_time_step") &
        result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_time_step(cell, time_step) bind(c, name="shearcell_cell_set_time_step") &
        result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), value :: time_step
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_automatic_time_step(cell) &
        bind(c, name="shearcell_cell_set_automatic_time_step") result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: cell
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_admissible_overlap(cell, out) &
        bind(c, name="shearcell_cell_admissible_overlap") result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_admissible_overlap(cell, fraction) &
        bind(c, name="shearcell_cell_set_admissible_overlap") result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), value :: fraction
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_gravity(cell, gravity) bind(c, name="shearcell_cell_set_gravity") result(status)
      import :: c_int32_t, c_ptr, ShearcellVec3
      type(c_ptr), value :: cell
      type(ShearcellVec3), value :: gravity
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_bind_to_walls(cell, within, bound) bind(c, name="shearcell_cell_bind_to_walls") &
        result(status)
      import :: c_int32_t, c_ptr, c_double, c_size_t
      type(c_ptr), value :: cell
      real(c_double), value :: within
      integer(c_size_t), intent(out) :: bound
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_bound_count(cell, out) bind(c, name="shearcell_cell_bound_count") result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_info(cell, out) bind(c, name="shearcell_cell_info") result(status)
      import :: c_int32_t, c_ptr, ShearcellCellInfo
      type(c_ptr), value :: cell
      type(ShearcellCellInfo), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_central_region(cell, fraction, out) bind(c, name="shearcell_cell_central_region") &
        result(status)
      import :: c_int32_t, c_ptr, c_double, ShearcellRegion
      type(c_ptr), value :: cell
      real(c_double), value :: fraction
      type(ShearcellRegion), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_measure(cell, region, out) bind(c, name="shearcell_cell_measure") result(status)
      import :: c_int32_t, c_ptr, ShearcellRegion, ShearcellMeasurement
      type(c_ptr), value :: cell
      type(ShearcellRegion), intent(in) :: region
      type(ShearcellMeasurement), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_measure_central(cell, fraction, out) bind(c, name="shearcell_cell_measure_central") &
        result(status)
      import :: c_int32_t, c_ptr, c_double, ShearcellMeasurement
      type(c_ptr), value :: cell
      real(c_double), value :: fraction
      type(ShearcellMeasurement), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_measure_cell(cell, out) bind(c, name="shearcell_cell_measure_cell") result(status)
      import :: c_int32_t, c_ptr, ShearcellMeasurement
      type(c_ptr), value :: cell
      type(ShearcellMeasurement), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_strain_rate_from_displacements(cell, region, before, count, interval, out, valid) &
        bind(c, name="shearcell_cell_strain_rate_from_displacements") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double, ShearcellRegion
      type(c_ptr), value :: cell
      type(ShearcellRegion), intent(in) :: region
      real(c_double), intent(in) :: before(*)
      integer(c_size_t), value :: count
      real(c_double), value :: interval
      real(c_double), intent(out) :: out(9)
      integer(c_int32_t), intent(out) :: valid
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_particle_count(cell, out) bind(c, name="shearcell_cell_particle_count") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_positions(cell, out, count) bind(c, name="shearcell_cell_positions") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_velocities(cell, out, count) bind(c, name="shearcell_cell_velocities") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_angular_velocities(cell, out, count) bind(c, name="shearcell_cell_angular_velocities") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_orientations(cell, out, count) bind(c, name="shearcell_cell_orientations") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_radii(cell, out, count) bind(c, name="shearcell_cell_radii") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_masses(cell, out, count) bind(c, name="shearcell_cell_masses") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_shape_ids(cell, out, count) bind(c, name="shearcell_cell_shape_ids") result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_int32_t), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_contacts(cell, out, count) bind(c, name="shearcell_cell_contacts") result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellContact
      type(c_ptr), value :: cell
      type(ShearcellContact), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_impose_velocity_gradient(cell, l, affine) &
        bind(c, name="shearcell_cell_impose_velocity_gradient") result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(in) :: l(9)
      integer(c_int32_t), value :: affine
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_release_velocity_gradient(cell) &
        bind(c, name="shearcell_cell_release_velocity_gradient") result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: cell
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_velocity_gradient(cell, out, active) bind(c, name="shearcell_cell_velocity_gradient") &
        result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out) :: out(9)
      integer(c_int32_t), intent(out) :: active
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_apply_strain_increment(cell, dh, steps, affine, out) &
        bind(c, name="shearcell_cell_apply_strain_increment") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double, ShearcellMeasurement
      type(c_ptr), value :: cell
      real(c_double), intent(in) :: dh(9)
      integer(c_size_t), value :: steps
      integer(c_int32_t), value :: affine
      type(ShearcellMeasurement), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_snapshot_size(cell, out) bind(c, name="shearcell_cell_snapshot_size") result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_write_snapshot(cell, buffer, length, written) &
        bind(c, name="shearcell_cell_write_snapshot") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_int8_t
      type(c_ptr), value :: cell
      integer(c_int8_t), intent(out) :: buffer(*)
      integer(c_size_t), value :: length
      integer(c_size_t), intent(out) :: written
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_restore_snapshot(cell, buffer, length) &
        bind(c, name="shearcell_cell_restore_snapshot") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_int8_t
      type(c_ptr), value :: cell
      integer(c_int8_t), intent(in) :: buffer(*)
      integer(c_size_t), value :: length
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_state_hash(cell, out) bind(c, name="shearcell_cell_state_hash") result(status)
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: cell
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_principal_inertias(cell, out, count) &
        bind(c, name="shearcell_cell_principal_inertias") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    ! ----- polyhedra ---------------------------------------------------------------------------

    function shearcell_capacity_mixed(particles, out) bind(c, name="shearcell_capacity_mixed") result(status)
      import :: c_int32_t, c_size_t, ShearcellCapacity
      integer(c_size_t), value :: particles
      type(ShearcellCapacity), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_polyhedron_def_default() bind(c, name="shearcell_polyhedron_def_default") &
        result(def)
      import :: ShearcellPolyhedronDef
      type(ShearcellPolyhedronDef) :: def
    end function

    function shearcell_cell_add_regular_shape(cell, kind, core_size, rounding, shape_id) &
        bind(c, name="shearcell_cell_add_regular_shape") result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: kind
      real(c_double), value :: core_size
      real(c_double), value :: rounding
      integer(c_int32_t), intent(out) :: shape_id
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_add_convex_shape(cell, vertices, count, rounding, shape_id, frame) &
        bind(c, name="shearcell_cell_add_convex_shape") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double, ShearcellBodyFrame
      type(c_ptr), value :: cell
      real(c_double), intent(in) :: vertices(*)
      integer(c_size_t), value :: count
      real(c_double), value :: rounding
      integer(c_int32_t), intent(out) :: shape_id
      type(ShearcellBodyFrame), intent(out), optional :: frame
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_add_polyhedron(cell, def, index) bind(c, name="shearcell_cell_add_polyhedron") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellPolyhedronDef
      type(c_ptr), value :: cell
      type(ShearcellPolyhedronDef), intent(in) :: def
      integer(c_size_t), intent(out) :: index
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_shape_info(cell, shape_id, out) bind(c, name="shearcell_cell_shape_info") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellShapeInfo
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: shape_id
      type(ShearcellShapeInfo), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_shape_vertices(cell, shape_id, out, count) &
        bind(c, name="shearcell_cell_shape_vertices") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: cell
      integer(c_int32_t), value :: shape_id
      real(c_double), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    ! ----- threads ------------------------------------------------------------------------------

    function shearcell_cell_step_parallel(cell, count, pool, steps_done) &
        bind(c, name="shearcell_cell_step_parallel") result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellParallelFor
      type(c_ptr), value :: cell
      integer(c_size_t), value :: count
      type(ShearcellParallelFor), intent(in) :: pool
      integer(c_size_t), intent(out), optional :: steps_done
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_protocol_step_parallel(cell, count, pool, steps_done) &
        bind(c, name="shearcell_cell_protocol_step_parallel") result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellParallelFor
      type(c_ptr), value :: cell
      integer(c_size_t), value :: count
      type(ShearcellParallelFor), intent(in) :: pool
      integer(c_size_t), intent(out), optional :: steps_done
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_set_threads(cell, threads) bind(c, name="shearcell_cell_set_threads") result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), value :: threads
      integer(c_int32_t) :: status
    end function

    function shearcell_cell_threads(cell, out) bind(c, name="shearcell_cell_threads") result(status)
      import :: c_int32_t, c_ptr, c_size_t
      type(c_ptr), value :: cell
      integer(c_size_t), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    ! ----- continuum ----------------------------------------------------------------------------

    function shearcell_continuum_params_default(paper_case, out) &
        bind(c, name="shearcell_continuum_params_default") result(status)
      import :: c_int32_t, ShearcellContinuumParams
      integer(c_int32_t), value :: paper_case
      type(ShearcellContinuumParams), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_create(params, out, message) bind(c, name="shearcell_continuum_create") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellContinuumParams, ShearcellMessage
      type(ShearcellContinuumParams), intent(in) :: params
      type(c_ptr), intent(out) :: out
      type(ShearcellMessage), intent(out), optional :: message
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_destroy(continuum) bind(c, name="shearcell_continuum_destroy") result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: continuum
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_last_error(continuum, buffer, length, written) &
        bind(c, name="shearcell_continuum_last_error") result(status)
      import :: c_int32_t, c_ptr, c_char, c_size_t
      type(c_ptr), value :: continuum
      character(kind=c_char), intent(out) :: buffer(*)
      integer(c_size_t), value :: length
      integer(c_size_t), intent(out) :: written
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_step(continuum, dt, count, steps_done) bind(c, name="shearcell_continuum_step") &
        result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: continuum
      real(c_double), value :: dt
      integer(c_size_t), value :: count
      integer(c_size_t), intent(out), optional :: steps_done
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_set_external_load(continuum, load) &
        bind(c, name="shearcell_continuum_set_external_load") result(status)
      import :: c_int32_t, c_ptr, c_double
      type(c_ptr), value :: continuum
      real(c_double), value :: load
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_measure(continuum, out) bind(c, name="shearcell_continuum_measure") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellContinuumMeasurement
      type(c_ptr), value :: continuum
      type(ShearcellContinuumMeasurement), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_info(continuum, out) bind(c, name="shearcell_continuum_info") result(status)
      import :: c_int32_t, c_ptr, ShearcellContinuumInfo
      type(c_ptr), value :: continuum
      type(ShearcellContinuumInfo), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_profile(continuum, column, out, count) &
        bind(c, name="shearcell_continuum_profile") result(status)
      import :: c_int32_t, c_ptr, c_size_t, ShearcellContinuumRow
      type(c_ptr), value :: continuum
      integer(c_size_t), value :: column
      type(ShearcellContinuumRow), intent(out), optional :: out(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_face_velocities(continuum, column, u_x, u_z, count) &
        bind(c, name="shearcell_continuum_face_velocities") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double
      type(c_ptr), value :: continuum
      integer(c_size_t), value :: column
      real(c_double), intent(out), optional :: u_x(*)
      real(c_double), intent(out), optional :: u_z(*)
      integer(c_size_t), intent(inout) :: count
      integer(c_int32_t) :: status
    end function

    function shearcell_continuum_state_hash(continuum, out) bind(c, name="shearcell_continuum_state_hash") &
        result(status)
      import :: c_int32_t, c_ptr, c_int64_t
      type(c_ptr), value :: continuum
      integer(c_int64_t), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_params_create(law, time_step, manifold_mode, corrections, out, message) &
        bind(c, name="shearcell_pair_params_create") result(status)
      import :: c_int32_t, c_ptr, c_double, ShearcellContactLaw, ShearcellMessage
      type(ShearcellContactLaw), intent(in) :: law
      real(c_double), value :: time_step
      integer(c_int32_t), value :: manifold_mode
      integer(c_int32_t), value :: corrections
      type(c_ptr), intent(out) :: out
      type(ShearcellMessage), intent(out), optional :: message
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_params_destroy(params) bind(c, name="shearcell_pair_params_destroy") &
        result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: params
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_create_regular(kind, core_size, rounding, out, message) &
        bind(c, name="shearcell_pair_shape_create_regular") result(status)
      import :: c_int32_t, c_ptr, c_double, ShearcellMessage
      integer(c_int32_t), value :: kind
      real(c_double), value :: core_size
      real(c_double), value :: rounding
      type(c_ptr), intent(out) :: out
      type(ShearcellMessage), intent(out), optional :: message
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_create_convex(vertices, count, rounding, out, frame, message) &
        bind(c, name="shearcell_pair_shape_create_convex") result(status)
      import :: c_int32_t, c_ptr, c_size_t, c_double, ShearcellBodyFrame, ShearcellMessage
      real(c_double), intent(in) :: vertices(*)
      integer(c_size_t), value :: count
      real(c_double), value :: rounding
      type(c_ptr), intent(out) :: out
      type(ShearcellBodyFrame), intent(out), optional :: frame
      type(ShearcellMessage), intent(out), optional :: message
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_info(shape, out) bind(c, name="shearcell_pair_shape_info") &
        result(status)
      import :: c_int32_t, c_ptr, ShearcellShapeInfo
      type(c_ptr), value :: shape
      type(ShearcellShapeInfo), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_destroy(shape) bind(c, name="shearcell_pair_shape_destroy") &
        result(status)
      import :: c_int32_t, c_ptr
      type(c_ptr), value :: shape
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_sphere_sphere(params, a, b, history, advance, out) &
        bind(c, name="shearcell_pair_sphere_sphere") result(status)
      import :: c_int32_t, c_ptr, ShearcellPairBody, ShearcellSphereHistory, ShearcellPairForce
      type(c_ptr), value :: params
      type(ShearcellPairBody), intent(in) :: a
      type(ShearcellPairBody), intent(in) :: b
      type(ShearcellSphereHistory), intent(inout) :: history
      integer(c_int32_t), value :: advance
      type(ShearcellPairForce), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_sphere_wall(params, a, wall, history, advance, out) &
        bind(c, name="shearcell_pair_sphere_wall") result(status)
      import :: c_int32_t, c_ptr, ShearcellPairBody, ShearcellPairWall, ShearcellSphereHistory, &
          ShearcellPairForce
      type(c_ptr), value :: params
      type(ShearcellPairBody), intent(in) :: a
      type(ShearcellPairWall), intent(in) :: wall
      type(ShearcellSphereHistory), intent(inout) :: history
      integer(c_int32_t), value :: advance
      type(ShearcellPairForce), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_pair(params, a, shape_a, b, shape_b, history, advance, out) &
        bind(c, name="shearcell_pair_shape_pair") result(status)
      import :: c_int32_t, c_ptr, ShearcellPairBody, ShearcellShapeHistory, ShearcellPairForce
      type(c_ptr), value :: params
      type(ShearcellPairBody), intent(in) :: a
      type(c_ptr), value :: shape_a
      type(ShearcellPairBody), intent(in) :: b
      type(c_ptr), value :: shape_b
      type(ShearcellShapeHistory), intent(inout) :: history
      integer(c_int32_t), value :: advance
      type(ShearcellPairForce), intent(out) :: out
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_sphere_sphere_batch(params, bodies, body_count, pairs, count, &
        histories, advance, out, bad_index) &
        bind(c, name="shearcell_pair_sphere_sphere_batch") result(status)
      import :: c_int32_t, c_size_t, c_ptr, ShearcellPairBody, ShearcellSphereHistory, &
          ShearcellPairForce
      type(c_ptr), value :: params
      type(ShearcellPairBody), intent(in) :: bodies(*)
      integer(c_size_t), value :: body_count
      integer(c_int32_t), intent(in) :: pairs(*)
      integer(c_size_t), value :: count
      type(ShearcellSphereHistory), intent(inout) :: histories(*)
      integer(c_int32_t), value :: advance
      type(ShearcellPairForce), intent(out) :: out(*)
      integer(c_size_t), intent(out), optional :: bad_index
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_pair_batch(params, bodies, shapes, body_count, pairs, count, &
        histories, advance, out, bad_index) &
        bind(c, name="shearcell_pair_shape_pair_batch") result(status)
      import :: c_int32_t, c_size_t, c_ptr, ShearcellPairBody, ShearcellShapeHistory, &
          ShearcellPairForce
      type(c_ptr), value :: params
      type(ShearcellPairBody), intent(in) :: bodies(*)
      type(c_ptr), intent(in) :: shapes(*)
      integer(c_size_t), value :: body_count
      integer(c_int32_t), intent(in) :: pairs(*)
      integer(c_size_t), value :: count
      type(ShearcellShapeHistory), intent(inout) :: histories(*)
      integer(c_int32_t), value :: advance
      type(ShearcellPairForce), intent(out) :: out(*)
      integer(c_size_t), intent(out), optional :: bad_index
      integer(c_int32_t) :: status
    end function

    function shearcell_pair_shape_wall(params, a, shape, wall, history, advance, out) &
        bind(c, name="shearcell_pair_shape_wall") result(status)
      import :: c_int32_t, c_ptr, ShearcellPairBody, ShearcellPairWall, ShearcellShapeHistory, &
          ShearcellPairForce
      type(c_ptr), value :: params
      type(ShearcellPairBody), intent(in) :: a
      type(c_ptr), value :: shape
      type(ShearcellPairWall), intent(in) :: wall
      type(ShearcellShapeHistory), intent(inout) :: history
      integer(c_int32_t), value :: advance
      type(ShearcellPairForce), intent(out) :: out
      integer(c_int32_t) :: status
    end function
  end interface

contains

  ! Length of a NUL-terminated C string.
  function shearcell_c_strlen(text) result(n)
    type(c_ptr), intent(in) :: text
    integer :: n
    character(kind=c_char), pointer :: chars(:)
    n = 0
    if (.not. c_associated(text)) return
    call c_f_pointer(text, chars, [huge(0)])
    do while (chars(n + 1) /= c_null_char)
      n = n + 1
    end do
  end function shearcell_c_strlen

  ! The static text of a status as a Fortran string.
  function shearcell_status_text(status) result(text)
    integer(c_int32_t), intent(in) :: status
    character(len=:), allocatable :: text
    type(c_ptr) :: p
    character(kind=c_char), pointer :: chars(:)
    integer :: i, n
    p = shearcell_status_string(status)
    n = shearcell_c_strlen(p)
    call c_f_pointer(p, chars, [n])
    allocate(character(len=n) :: text)
    do i = 1, n
      text(i:i) = chars(i)
    end do
  end function shearcell_status_text

  ! The text of a creation message as a Fortran string.
  function shearcell_message_text(message) result(text)
    type(ShearcellMessage), intent(in) :: message
    character(len=:), allocatable :: text
    integer :: i, n
    n = 0
    do while (n < int(SHEARCELL_MESSAGE_CAPACITY))
      if (message%text(n + 1) == c_null_char) exit
      n = n + 1
    end do
    allocate(character(len=n) :: text)
    do i = 1, n
      text(i:i) = message%text(i)
    end do
  end function shearcell_message_text

  ! The last error of a handle as a Fortran string ("" if none).
  function shearcell_last_error_text(cell) result(text)
    type(c_ptr), intent(in) :: cell
    character(len=:), allocatable :: text
    character(kind=c_char), allocatable :: buffer(:)
    integer(c_size_t) :: written
    integer(c_int32_t) :: status
    character(kind=c_char) :: probe(1)
    integer :: i, n
    status = shearcell_cell_last_error(cell, probe, 1_c_size_t, written)
    if (status /= SHEARCELL_STATUS_OK .and. status /= SHEARCELL_STATUS_BUFFER_TOO_SMALL) then
      text = ""
      return
    end if
    allocate(buffer(max(written, 1_c_size_t)))
    status = shearcell_cell_last_error(cell, buffer, int(size(buffer), c_size_t), written)
    n = int(written) - 1
    if (status /= SHEARCELL_STATUS_OK .or. n < 0) then
      text = ""
      return
    end if
    allocate(character(len=n) :: text)
    do i = 1, n
      text(i:i) = buffer(i)
    end do
  end function shearcell_last_error_text

end module shearcell
