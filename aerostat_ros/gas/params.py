"""The gas models' parameters in one table (docs/gas.md), as energy/params.py holds the energy models':
the film (its optical and thermal figures), the radiation from the Earth and the sky, the gas, the superpressure
limits, the ballonet's pump and valve, and the pressure controller's band.  ``GasConfig`` takes its defaults
from here."""

from aerostat_ros.param import Param

PARAMS = (
    Param("gas_rate_hz", 0.1, "how often the film's and the gas's temperatures, the superpressure and the "
          "ballonet step (sim time): their time constants are minutes, and Runge-Kutta at 10 s keeps a day's "
          "temperatures within 1e-3 K of 1 s steps, for a tenth of the cost", unit="Hz", low=0.001, high=100.0),
    # --- the film (docs/gas.md §2): BLE's PE01 polyethylene ------------------------------------------------
    Param("film_solar_absorptivity", 0.01435, "the film's absorptivity of sunlight (BLE's PE01 polyethylene)",
          low=0.0, high=1.0),
    Param("film_reflectivity", 0.0291, "the film's reflectivity, sunlight and infrared (BLE's PE01)",
          low=0.0, high=1.0),
    Param("film_ir_absorptivity", 0.04587, "the film's infrared absorptivity (= emissivity) at 210 K (BLE's "
          "PE01)", low=0.0, high=1.0),
    Param("film_ir_absorptivity_per_k", 0.000232, "its change per kelvin above 210 K (BLE's PE01)",
          unit="1/K", low=-0.01, high=0.01),
    Param("film_areal_mass_kg_m2", 0.0957, "the film's mass per area (BLE's envelope: 68.5 kg over the 716 m^2 of "
          "its 1804 m^3 sphere)", unit="kg/m^2", low=1e-4, high=10.0),
    Param("film_specific_heat_j_kgk", 1500.0, "the film's specific heat (BLE's c_f)", unit="J/(kg K)",
          low=1.0, high=10000.0),
    # --- radiation from below and above (docs/gas.md §2) ---------------------------------------------------
    Param("earth_ir_w_m2", 250.0, "the infrared the Earth and the air below send up (BLE's q_up)", unit="W/m^2",
          low=0.0, high=1000.0),
    Param("sky_ir_w_m2", 0.0, "the infrared the sky above sends down (0: none, the coldest nights)",
          unit="W/m^2", low=0.0, high=1000.0),
    # --- the gas and the superpressure (docs/gas.md §3) ---------------------------------------------------
    Param("superpressure_initial_pa", 1000.0, "the superpressure at the start, the gas at the air's temperature: "
          "it sets the helium the hull holds", unit="Pa", low=1.0, high=1.0e5),
    Param("ballonet_initial_fraction", 0.1, "the share of the hull's volume the ballonet's air fills at the start",
          low=0.0, high=0.99),
    Param("superpressure_burst_pa", 2380.0, "the superpressure the hull bursts at (BLE's envelope)", unit="Pa",
          low=1.0, high=1.0e5),
    Param("superpressure_min_pa", 150.0, "below this the hull goes slack and loses its shape (HiSentinel80's "
          "minimum, Riboldi et al. 2022)", unit="Pa", low=0.0, high=1.0e5),
    Param("superpressure_warn_margin_pa", 150.0, "a warning this close to either limit (BLE's safety margin)",
          unit="Pa", low=0.0, high=1.0e5),
    # --- the ballonet's pump and valve, and their controller (docs/gas.md §4) ------------------------------
    Param("ballonet_valve_diameter_m", 0.04, "the valve's orifice (BLE's 4 cm)", unit="m", low=1e-3, high=5.0),
    Param("ballonet_valve_discharge_coefficient", 0.62, "the orifice's discharge coefficient (BLE's, a sharp "
          "edge)", low=0.01, high=1.0),
    Param("ballonet_pump_max_w", 400.0, "the pump's largest electrical power (BLE's)", unit="W", low=0.0,
          high=1.0e5),
    Param("ballonet_pump_efficiency", 0.34, "the pump's air power (volume flow x pressure rise) over its "
          "electrical power: BLE's fan moves 0.4 kg/Wh at a pressure ratio of 1.05 and 100 W, 0.34 at 6 kPa and "
          "210 K", low=0.001, high=1.0),
    Param("ballonet_pump_below_pa", 400.0, "the controller pumps air in below this superpressure",
          unit="Pa", low=0.0, high=1.0e5),
    Param("ballonet_vent_above_pa", 2000.0, "and vents air out above this one", unit="Pa", low=0.0, high=1.0e5),
    Param("ballonet_hysteresis_pa", 100.0, "each acts until the superpressure is this far inside the band",
          unit="Pa", low=0.0, high=1.0e5),
)
