"""The FreeCAD programs of the corpus: one small part, milled in FreeCAD's Path
workbench and written by five of its post-processors.

Run it with FreeCAD's headless interpreter (Debian: ``apt-get install
freecad-python3``; the committed files came from FreeCAD 0.20.2)::

    OUT=tests/corpus freecadcmd tests/corpus/make_freecad.py

The part: a 50 x 40 x 10 mm plate (top face at Z0, program origin at its
lower-left corner) with an 8 mm through hole, a 3 mm through hole and a
20 x 14 x 4 mm pocket. Operations: Adaptive clearing of the pocket (helical
entry), Helix milling of the 8 mm hole, the outside Profile (tool T1, 5 mm end
mill), then a tool change to T2 (3 mm drill) and peck Drilling of the 3 mm hole.
Nothing here is needed by the tests: they read the committed programs.
"""

import os

import FreeCAD
import Part
import PathScripts.PathAdaptive as PathAdaptive
import PathScripts.PathDrilling as PathDrilling
import PathScripts.PathHelix as PathHelix
import PathScripts.PathJob as PathJob
import PathScripts.PathProfile as PathProfile
import PathScripts.PathToolBit as PathToolBit
import PathScripts.PathToolController as PathToolController
import PathScripts.PathUtils as PathUtils

OUT = os.environ.get("OUT", ".")
os.makedirs(OUT, exist_ok=True)
BITS = FreeCAD.getHomePath() + "Mod/Path/Tools/Bit/"
CURRENT = [None]


class _Choose:
    """Headless stand-in for the GUI's tool-controller dialog: with two tool
    controllers in the job, FreeCAD asks the user which one a new operation uses."""

    @staticmethod
    def selectedToolController():
        return CURRENT[0]

    @staticmethod
    def chooseToolController(controllers):
        return CURRENT[0]


PathUtils.UserInput = _Choose
doc = FreeCAD.newDocument("plate")
box = Part.makeBox(50, 40, 10, FreeCAD.Vector(0, 0, -10))
hole = Part.makeCylinder(4, 10, FreeCAD.Vector(12, 12, -10))
small = Part.makeCylinder(1.5, 10, FreeCAD.Vector(40, 8, -10))
pocket = Part.makeBox(20, 14, 4, FreeCAD.Vector(24, 18, -4))
obj = doc.addObject("Part::Feature", "Plate")
obj.Shape = box.cut(hole).cut(small).cut(pocket)
doc.recompute()
job = PathJob.Create("Job", [obj])
doc.recompute()
model = job.Model.Group[0]
faces = model.Shape.Faces
def face_named(pred):
    for i, f in enumerate(faces):
        if pred(f):
            return "Face%d" % (i + 1)
    raise SystemExit("no face")
hole_face = face_named(lambda f: f.Surface.__class__.__name__ == "Cylinder" and abs(f.Surface.Radius - 4) < 1e-6)
small_face = face_named(lambda f: f.Surface.__class__.__name__ == "Cylinder" and abs(f.Surface.Radius - 1.5) < 1e-6)
floor_face = face_named(lambda f: f.Surface.__class__.__name__ == "Plane" and abs(f.CenterOfMass.z + 4) < 1e-6)
tc1 = job.Tools.Group[0]
tc1.HorizFeed = "600 mm/min"; tc1.VertFeed = "150 mm/min"; tc1.SpindleSpeed = 10000
tc1.HorizRapid = "3000 mm/min"; tc1.VertRapid = "1500 mm/min"
drill = PathToolBit.Factory.CreateFrom(BITS + "5mm_Drill.fctb", "Drill")
drill.Diameter = "3 mm"
tc2 = PathToolController.Create("TC: 3mm Drill", tool=drill, toolNumber=2)
tc2.HorizFeed = "200 mm/min"; tc2.VertFeed = "100 mm/min"; tc2.SpindleSpeed = 6000
job.Proxy.addToolController(tc2)
doc.recompute()

CURRENT[0] = tc1
adaptive = PathAdaptive.Create("Adaptive")
adaptive.Base = [(model, [floor_face])]
adaptive.ToolController = tc1
adaptive.StepOver = 40
adaptive.HelixAngle = 5
adaptive.HelixDiameterLimit = "3 mm"
adaptive.StepDown = "2 mm"
doc.recompute()

helix = PathHelix.Create("Helix")
helix.Base = [(model, [hole_face])]
helix.ToolController = tc1
helix.StepOver = 50
helix.FinalDepth = "-10.5 mm"
doc.recompute()

profile = PathProfile.Create("Profile")
profile.ToolController = tc1
profile.StepDown = "3.5 mm"
profile.FinalDepth = "-10.5 mm"
profile.processHoles = False
doc.recompute()

CURRENT[0] = tc2
drilling = PathDrilling.Create("Drilling")
drilling.Base = [(model, [small_face])]
drilling.ToolController = tc2
drilling.PeckEnabled = True
drilling.PeckDepth = "2 mm"
drilling.FinalDepth = "-11 mm"
doc.recompute()

postlist = [tc1, adaptive, helix, profile, tc2, drilling]
from PathScripts.post import linuxcnc_post, grbl_post, mach3_mach4_post, fanuc_post, centroid_post
posts = {
    "freecad_linuxcnc_mm.ngc": (linuxcnc_post, "--no-show-editor"),
    "freecad_linuxcnc_inch.ngc": (linuxcnc_post, "--no-show-editor --inches"),
    "freecad_grbl_mm.nc": (grbl_post, "--no-show-editor"),
    "freecad_mach3_mm.tap": (mach3_mach4_post, "--no-show-editor"),
    "freecad_linuxcnc_modal.ngc": (linuxcnc_post, "--no-show-editor --modal --axis-modal --line-numbers"),
    "freecad_centroid.nc": (centroid_post, "--no-show-editor"),
}
for name, (post, args) in posts.items():
    post.export(postlist, os.path.join(OUT, name), args)
    print("wrote", name)
