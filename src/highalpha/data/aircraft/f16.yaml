# F-16 aircraft data for highalpha: reference geometry, mass properties, engine installation and
# thrust-vectoring nozzle. Read by highalpha.aircraft.load_aircraft("f16").
#
# Every value carries its unit, its source (a key of `references`), where in the source it is,
# and a status:
#   source     - read from the cited document
#   assumed    - a modelling choice that the source implies but does not print (e.g. a zero offset)
#   estimated  - a project estimate from public material; the note says how; replace with data
#   public     - a widely published figure whose primary document was not checked here
format: highalpha-aircraft/1
name: f16
description: >-
  General Dynamics F-16A as simulated in NASA TP-1538 (Nguyen et al., 1979), with an
  axisymmetric pitch/yaw thrust-vectoring nozzle like the one flown on the F-16 VISTA (MATV
  programme, 1993). Mass properties are the TP-1538 nominal values; vary them per run.
frame: >-
  Positions are in ft in the aircraft reference frame: origin at the moment reference point
  (0.35 cbar on the mean aerodynamic chord, plane of symmetry, engine thrust line), x forward,
  y right, z down. The c.g. is given as xcg, a fraction of cbar aft of the MAC leading edge.
references:
  tp1538: >-
    Nguyen, L. T., Ogburn, M. E., Gilbert, W. P., Kibler, K. S., Brown, P. W., Deal, P. L.,
    "Simulator Study of Stall/Post-Stall Characteristics of a Fighter Airplane With Relaxed
    Longitudinal Static Stability", NASA TP-1538, December 1979 (NTRS 19800005879). Table I
    values verified from the report text (see shared data tp1538/notes/MANIFEST.md).
  stevens_lewis: >-
    Stevens, B. L., Lewis, F. L., Johnson, E. N., "Aircraft Control and Simulation", 3rd ed.,
    Wiley, 2016 (2nd ed. 2003, ISBN 0-471-37145-9): F-16 model listing.
  jsbsim_f16: >-
    JSBSim aircraft/f16/f16.xml ("General Dynamics F-16A Block-32", E. Hofman, revision 1.95),
    as shipped in the jsbsim 1.3.3 Python package: thruster location and AERORP.
  mscsim_f16: >-
    MScSim data/fdm/f16/f16_fdm.xml (M. M. Cel), github:marek-cel/mscsim at 04a739e7: engine
    "nozzle position expressed in BAS"; its aerodynamic moments (TP-1538, no c.g. transfer term)
    act about the BAS origin, i.e. the 0.35 cbar reference point.
  matv: >-
    F-16 VISTA Multi-Axis Thrust Vectoring (MATV) programme, 1993: General Electric F110-GE-100
    with the Axisymmetric Vectoring Exhaust Nozzle (AVEN), commonly published as able to vector
    the thrust 17 deg in any direction.
  tp1538_appendix_a: >-
    NASA TP-1538 Appendix A (flight control system): surface actuators (first-order lags,
    rate and position limits).

reference_geometry:
  wing_area: {value: 300.0, unit: ft^2, source: tp1538, location: Table I (report p. 43), status: source}
  span: {value: 30.0, unit: ft, source: tp1538, location: Table I (report p. 43), status: source}
  mean_aerodynamic_chord: {value: 11.32, unit: ft, source: tp1538, location: Table I (report p. 43), status: source}
  moment_reference_xcg:
    value: 0.35
    unit: '1'
    source: tp1538
    location: Table I (report p. 43); Appendix B (moments referenced to 0.35 cbar)
    status: source

mass_properties:
  weight: {value: 20500.0, unit: lbf, source: tp1538, location: Table I (report p. 43), status: source}
  ixx: {value: 9496.0, unit: slug*ft^2, source: tp1538, location: Table I (report p. 43), status: source}
  iyy: {value: 55814.0, unit: slug*ft^2, source: tp1538, location: Table I (report p. 43), status: source}
  izz: {value: 63100.0, unit: slug*ft^2, source: tp1538, location: Table I (report p. 43), status: source}
  ixz:
    value: 982.0
    unit: slug*ft^2
    source: tp1538
    location: Table I (report p. 43)
    status: source
    note: Ixz = integral of x z dm in body axes (x forward, z down), as Stevens & Lewis use it.
  xcg:
    value: 0.35
    unit: '1'
    source: tp1538
    location: Table I (report p. 43), reference c.g.
    status: source
    note: Nominal c.g. at the moment reference point; the report also studies aft c.g. positions.
  ycg:
    value: 0.0
    unit: ft
    source: tp1538
    location: Table I gives no lateral offset
    status: assumed
  zcg:
    value: 0.0
    unit: ft
    source: tp1538
    location: Table I gives no vertical position
    status: assumed
    note: >-
      C.g. on the thrust line, so undeflected thrust gives no pitching moment, as TP-1538 and
      Stevens & Lewis model it. JSBSim f16.xml has its thrust point 5.1 in above its c.g.

engine:
  thrust_database:
    value: f100_engine
    unit: ''
    source: tp1538
    location: Table VI (report p. 93), built by highalpha.builders.f100_engine
    status: source
  thrust_variant:
    value: tp1538
    unit: ''
    source: tp1538
    location: Table VI as printed; Mach below 0.2 clamped
    status: source
  angular_momentum:
    value: 160.0
    unit: slug*ft^2/s
    source: tp1538
    location: Appendix B (216.9 kg m^2/s), held fixed
    status: source
    note: Along +x body; Stevens & Lewis use the same constant (HX = 160).

nozzle:
  position:
    value: [-18.0, 0.0, 0.0]
    unit: ft
    source: jsbsim_f16
    location: thruster vs AERORP (jsbsim_f16); engine position vs BAS origin (mscsim_f16)
    status: estimated
    note: >-
      Nozzle exit 18.0 ft aft of the 0.35 cbar reference point, on the thrust line. Two open F-16
      models bracket it: JSBSim puts the thrust point 189.5 in (15.79 ft) aft of its aerodynamic
      reference point, MScSim puts the nozzle 6.18 m (20.28 ft) aft of its 0.35 cbar origin;
      18.0 ft is their midpoint (to within 0.04 ft). Replace with a drawing value when one is at
      hand.
  max_deflection:
    value: 17.0
    unit: deg
    source: matv
    location: AVEN vectoring capability, any direction
    status: public
  max_pitch:
    value: 17.0
    unit: deg
    source: matv
    location: AVEN vectoring capability, any direction
    status: public
  max_yaw:
    value: 17.0
    unit: deg
    source: matv
    location: AVEN vectoring capability, any direction
    status: public
  max_rate:
    value: 60.0
    unit: deg/s
    source: tp1538_appendix_a
    location: no public AVEN slew rate found; the F-16 stabilator actuator rate is used
    status: assumed

# Control surfaces (TP-1538 Appendix A actuators; the F-16 FCS code's highalpha.fcs.parameters.
# default_actuators holds the same numbers, and tests/test_aircraft_surfaces.py keeps them equal).
# Sign +1: each feeds the build-up input of its name as it is.
fcs: f16
surfaces:
  dh:
    unit: deg
    feeds: [dh]
    sign: 1
    role: pitch
    min: {value: -25.0, unit: deg, source: tp1538_appendix_a, location: 'stabilator: 0.0495 s lag, 60 deg/s, +-25 deg', status: source}
    max: {value: 25.0, unit: deg, source: tp1538_appendix_a, location: 'stabilator: 0.0495 s lag, 60 deg/s, +-25 deg', status: source}
    rate: {value: 60.0, unit: deg/s, source: tp1538_appendix_a, location: 'stabilator: 0.0495 s lag, 60 deg/s, +-25 deg', status: source}
    actuator: {value: 0.0495, unit: s, source: tp1538_appendix_a, location: 'stabilator: 0.0495 s lag, 60 deg/s, +-25 deg', status: source}
  da:
    unit: deg
    feeds: [da]
    sign: 1
    role: roll
    min: {value: -21.5, unit: deg, source: tp1538_appendix_a, location: 'ailerons (flaperons): 0.0495 s lag, 80 deg/s, +-21.5 deg', status: source}
    max: {value: 21.5, unit: deg, source: tp1538_appendix_a, location: 'ailerons (flaperons): 0.0495 s lag, 80 deg/s, +-21.5 deg', status: source}
    rate: {value: 80.0, unit: deg/s, source: tp1538_appendix_a, location: 'ailerons (flaperons): 0.0495 s lag, 80 deg/s, +-21.5 deg', status: source}
    actuator: {value: 0.0495, unit: s, source: tp1538_appendix_a, location: 'ailerons (flaperons): 0.0495 s lag, 80 deg/s, +-21.5 deg', status: source}
  dd:
    unit: deg
    feeds: [dd]
    sign: 1
    min: {value: -5.375, unit: deg, source: tp1538_appendix_a, location: 'differential tail: 0.0495 s lag, 60 deg/s; Table I +-5.375 deg (21.5/4)', status: source}
    max: {value: 5.375, unit: deg, source: tp1538_appendix_a, location: 'differential tail: 0.0495 s lag, 60 deg/s; Table I +-5.375 deg (21.5/4)', status: source}
    rate: {value: 60.0, unit: deg/s, source: tp1538_appendix_a, location: 'differential tail: 0.0495 s lag, 60 deg/s; Table I +-5.375 deg (21.5/4)', status: source}
    actuator: {value: 0.0495, unit: s, source: tp1538_appendix_a, location: 'differential tail: 0.0495 s lag, 60 deg/s; Table I +-5.375 deg (21.5/4)', status: source}
  dr:
    unit: deg
    feeds: [dr]
    sign: 1
    role: yaw
    min: {value: -30.0, unit: deg, source: tp1538_appendix_a, location: 'rudder: 0.0495 s lag, 120 deg/s, +-30 deg', status: source}
    max: {value: 30.0, unit: deg, source: tp1538_appendix_a, location: 'rudder: 0.0495 s lag, 120 deg/s, +-30 deg', status: source}
    rate: {value: 120.0, unit: deg/s, source: tp1538_appendix_a, location: 'rudder: 0.0495 s lag, 120 deg/s, +-30 deg', status: source}
    actuator: {value: 0.0495, unit: s, source: tp1538_appendix_a, location: 'rudder: 0.0495 s lag, 120 deg/s, +-30 deg', status: source}
  dlef:
    unit: deg
    feeds: [dlef]
    sign: 1
    min: {value: 0.0, unit: deg, source: tp1538_appendix_a, location: 'leading-edge flap: 0.136 s lag, 25 deg/s, 0..25 deg', status: source}
    max: {value: 25.0, unit: deg, source: tp1538_appendix_a, location: 'leading-edge flap: 0.136 s lag, 25 deg/s, 0..25 deg', status: source}
    rate: {value: 25.0, unit: deg/s, source: tp1538_appendix_a, location: 'leading-edge flap: 0.136 s lag, 25 deg/s, 0..25 deg', status: source}
    actuator: {value: 0.136, unit: s, source: tp1538_appendix_a, location: 'leading-edge flap: 0.136 s lag, 25 deg/s, 0..25 deg', status: source}
  dsb:
    unit: deg
    feeds: [dsb]
    sign: 1
    min: {value: 0.0, unit: deg, source: tp1538, location: Table I speed-brake travel 0..60 deg, status: source}
    max: {value: 60.0, unit: deg, source: tp1538, location: Table I speed-brake travel 0..60 deg, status: source}
    rate: {value: 30.0, unit: deg/s, source: tp1538, location: no rate in the report, status: assumed, note: 2 s to full travel}
    actuator: none
