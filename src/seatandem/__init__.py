"""seatandem: GNC stack and simulator for a co-operative AUV + USV pair.

Implements Villa, Aaltonen, Virta & Koskinen, "A Co-Operative Autonomous Offshore System for
Target Detection Using Multi-Sensor Technology", Remote Sens. 12(12):4106, 2020, and goes
beyond it. Layers and conventions: see the README and DESIGN.md.
"""

__version__ = "0.1.0"
