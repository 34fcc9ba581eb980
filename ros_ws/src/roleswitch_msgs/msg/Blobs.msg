# Every barcode pole detected in one camera image (shaped like cmvision's Blobs).
std_msgs/Header header   # stamp and frame of the image the blobs were found in
uint32 image_width       # [px]
uint32 image_height      # [px]
Blob[] blobs
