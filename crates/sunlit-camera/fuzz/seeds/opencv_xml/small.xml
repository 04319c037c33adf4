<?xml version="1.0"?>
<opencv_storage>
<K type_id="opencv-matrix"><rows>1</rows><cols>2</cols><dt>d</dt><data>1. 2.</data></K>
<l><_>1</_><_><a>"x y"</a></_></l><w>64 128</w></opencv_storage>
