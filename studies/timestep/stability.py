"""The largest stable timestep of the explicit quadratic drag on thin, light plates.

For plates of the flatfish's sizes (tail 0.20 x 0.20 m, head 0.30 x 0.40 m) and thicknesses
5-40 mm, released neutral in still water with a face-on speed and a flapping spin, prints the
largest physics timestep (1/60 s divided by 1, 2, 3, 4, 6, 8, 12, 16, 24 or 32) at which kinetic
energy never grows, per integrator, beside the linearised bound 2 T / (C_D v), and the position
error after 1 s at the default 1/480 s. Usage: python studies/timestep/stability.py
"""

from __future__ import annotations

from aquaevo.physics import PhysicsSettings
from aquaevo.water import WaterConfig
from aquaevo.water.stability import PlateCase, largest_stable_timestep, position_error


def main() -> None:
    water = WaterConfig()
    default = PhysicsSettings()
    print("thickness  plate      v0   w0   | largest stable dt: euler implicitfast rk4 | "
          f"bound 2T/(C_D v) | error @1/{round(1 / default.timestep)}")
    for thickness in (0.005, 0.01, 0.02, 0.04):
        for length, width in ((0.20, 0.20), (0.30, 0.40)):
            for speed, spin in ((3.0, 12.0), (1.0, 6.0)):
                case = PlateCase(length, width, thickness, speed, spin)
                cells = []
                for integrator in ("euler", "implicitfast", "rk4"):
                    dt = largest_stable_timestep(case, integrator, water)
                    cells.append("none" if dt is None else f"1/{round(1 / dt)}")
                bound = 2 * thickness / (water.cd_box * speed)
                err = position_error(case, default.timestep, default.integrator, water)
                print(f"{thickness * 1000:5.0f} mm  {length:.2f}x{width:.2f}  {speed:3.0f}  "
                      f"{spin:3.0f}   | {cells[0]:>24} {cells[1]:>12} {cells[2]:>6} | "
                      f"1/{1 / bound:5.0f} s        | {100 * err:5.1f} %")


if __name__ == "__main__":
    main()
