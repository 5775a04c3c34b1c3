<?xml version="1.0"?>
<package format="3"><name>fixture_meshes</name><version>0.0.0</version><description>test meshes</description><maintainer email="x@example.org">x</maintainer><license>MIT</license></package>
