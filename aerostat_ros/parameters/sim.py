"""The aerostat_sim node's parameters (docs/ros_interface.md shows them; those with a MAVLink id are the SIM_*
parameters a ground station sees through the bridge): its own, the stepper's (aerostat_ros/sim/params.py) and the
sensors' (aerostat_ros/sensors/params.py), the energy models' (aerostat_ros/energy/params.py), then the frame prefix
and the model."""

from aerostat_ros.param import Param

from aerostat_ros.energy.params import PARAMS as ENERGY
from aerostat_ros.param import by_name
from aerostat_ros.sim.params import STEPPING_PARAMS

from .common import FRAME, MODEL
from .sensors import PARAMS as SENSORS

STEPPING = by_name(STEPPING_PARAMS)         # the stepper's, each in its place here

PARAMS = (
    Param("physics_rate_hz", 200.0, "RK4 step rate (sim time)",
          unit="Hz", low=10.0, high=5000.0, read_only=True, mavlink_id="SIM_PHYS_HZ"),
    STEPPING["publish_rate_hz"],
    STEPPING["real_time_factor"],
    STEPPING["lockstep"],
    STEPPING["lockstep_steps"],
    Param("command_timeout_s", 0.5, "sim seconds without a command before thrust goes to zero",
          unit="s", low=0.01, high=3600.0, mavlink_id="SIM_CMD_TIMEOUT"),
    Param("publish_clock", True, "publish /clock with sim time", read_only=True),
    STEPPING["clock_rate_hz"],
    STEPPING["controller_lockstep"],
    STEPPING["controller_timeout_s"],
    Param("allow_quitting", True, "set_simulation_state QUITTING shuts the sim down (false: refused, for a sim on a "
          "graph that others reach; docs/security.md); set at start only", read_only=True),
    Param("model_folders", [], "folders whose model files (*.yaml) spawn_entity and get_spawnables may use, "
          "beside the package's config/; a file elsewhere is refused (docs/security.md); set at start only",
          read_only=True),
    Param("max_request_age_s", 2.0, "arm and reset requests older than this (sent, then not served in time: the "
          "sender has given up on them) are refused", unit="s", low=0.1, high=60.0),
    Param("start_armed", False, "armed at start and after reset (disarmed: zero thrust)",
          read_only=True, mavlink_id="SIM_START_ARMED"),
    Param("wind_speed_mps", 0.0, "mean horizontal wind speed (MAVLink SIM_WIND_SPD)",
          unit="m/s", low=0.0, high=100.0, mavlink_id="SIM_WIND_SPD"),
    Param("wind_from_deg", 0.0, "compass direction the mean wind blows from (0 = from the north; SIM_WIND_DIR)",
          unit="deg", low=0.0, high=360.0, mavlink_id="SIM_WIND_DIR"),
    Param("wind_up_mps", 0.0, "mean vertical wind, m/s, up positive", unit="m/s", low=-20.0, high=20.0),
    Param("wind_file", "", "a YAML file with a wind: mapping (profile_rows over altitude, gusts, custom "
          "turbulence; docs/model.md §19.6); its profile replaces the speed and direction above"),
    Param("wind_turbulence_level", 0, "Dryden turbulence of MIL-F-8785C at the vehicle's altitude: 0 none, 1 "
          "light, 2 moderate, 3 severe (SIM_TURB_LVL)", low=0, high=3, mavlink_id="SIM_TURB_LVL"),
    Param("wind_turbulence_intensity_mps", 0.0, "0: the level's intensities; > 0: this sigma on every axis with "
          "the level's scale lengths (SIM_WIND_TURB)", unit="m/s", low=0.0, high=20.0, mavlink_id="SIM_WIND_TURB"),
    Param("wind_seed", 0, "turbulence seed (vehicle k of a fleet uses seed + k)", low=0, high=16777215),
    Param("wind_reference_speed_floor_mps", 1.0, "the frozen-field reference speed is max(|mean wind|, this)",
          unit="m/s", low=0.01, high=100.0),
    Param("wind_gust_amplitude_mps", 2.0, "amplitude of the gust wind/trigger_gust starts",
          unit="m/s", low=0.0, high=50.0),
    Param("wind_gust_length_m", 50.0, "gust length d_m (rise distance)", unit="m", low=0.1, high=10000.0),
    Param("wind_gust_from_deg", 0.0, "compass direction the gust blows from", unit="deg", low=0.0, high=360.0),
    Param("wind_input_timeout_s", 1.0, "sim seconds a wind/input message replaces the wind field",
          unit="s", low=0.01, high=3600.0),
    Param("allocator_in_process", False, "host each vehicle's aerostat_allocator in this process and take its "
          "thruster commands straight from it (no thrusters/command subscription; the allocator still publishes "
          "the topic): one hop less for a controller's wrench", read_only=True),
    Param("allocator_params_file", "", "parameter file of the in-process allocators (their node name is "
          "aerostat_allocator); they take no other ROS arguments of this process", read_only=True),
    Param("vehicles", [], "a fleet in this one sim: entries NAMESPACE[:PRESET_OR_YAML][@EAST,NORTH[,UP]], each "
          "vehicle's topics and services under /NAMESPACE and its frames prefixed NAMESPACE/; empty = one vehicle "
          "in the node's own namespace", read_only=True),
) + SENSORS + ENERGY + FRAME + MODEL

# the parameters that make the wind (docs/simulator.md), settable while the sim runs
WIND = ("wind_speed_mps", "wind_from_deg", "wind_up_mps", "wind_file", "wind_turbulence_level",
        "wind_turbulence_intensity_mps", "wind_seed", "wind_reference_speed_floor_mps")
