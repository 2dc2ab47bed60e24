<?xml version="1.0"?>
<package format="2">
  <name>haptic_drake</name>
  <version>0.1.0</version>
  <description>Barrett BH8-280 hand and YCB object models for haptic-drake.</description>
  <maintainer email="haptic-drake@example.org">haptic-drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
