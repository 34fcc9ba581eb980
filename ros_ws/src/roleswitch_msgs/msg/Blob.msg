# One decoded barcode pole seen by a robot's camera (shaped like cmvision's Blob).

# Object kinds (the code table in roleswitch_robot's palette file maps barcodes to these).
uint8 KIND_UNKNOWN=0
uint8 KIND_ENEMY=1
uint8 KIND_BASE=2
uint8 KIND_MINE=3
uint8 KIND_MARKER=4
uint8 KIND_ROBOT_ALIVE=5
uint8 KIND_ROBOT_DEAD=6

uint8 kind             # one of KIND_*
string code            # decoded barcode, colour names top to bottom joined by '-', e.g. "red-green-red"
uint32 object_id       # world object id when known (simulation ground truth), else 0
float64 bearing        # [rad] angle from the optical axis, CCW positive (REP 103)
float64 range          # [m] estimated distance from the camera to the pole
float64 forward        # [m] the pole in the robot's frame: ahead (a detector: range * cos(bearing))
float64 left           # [m] ... and to the left (range * sin(bearing)); forward = left = 0 with range > 0: unset
uint32 x               # [px] left column of the pole's bounding box
uint32 y               # [px] top row of the pole's bounding box
uint32 width           # [px] bounding box width
uint32 height          # [px] bounding box height
uint32 area            # [px] number of pixels of the pole's three bands
float32 confidence     # [0..1] how cleanly the three bands were segmented
