# The tools make_freecad.py gave FreeCAD for the freecad_*.ngc/.nc/.tap programs of this
# folder, as a machine file's tool table (minimill simulate PROGRAM --fit --machine THIS).
extends: default
tools:
  # FreeCAD 0.20's "5mm Endmill" bit (Mod/Path/Tools/Bit/5mm_Endmill.fctb): Ø5 mm,
  # CuttingEdgeHeight 30 mm; the bit gives no flute count: two, FreeCAD's default.
  1: {diameter_m: 0.005, teeth: 2, flute_length_m: 0.030}
  # The 5mm_Drill bit made Ø3 mm (make_freecad.py); a Ø3 mm jobber drill's flutes are 33 mm
  # (DIN 338). The cutting model sees it as a two-fluted side cutter: it gives no thrust.
  2: {diameter_m: 0.003, teeth: 2, flute_length_m: 0.033}
