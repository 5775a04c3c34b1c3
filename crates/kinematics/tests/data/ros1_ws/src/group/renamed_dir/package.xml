<?xml version="1.0"?>
<package format="2"><name>fixture_ros1</name><version>0.0.0</version><description>d</description><maintainer email="x@example.org">x</maintainer><license>MIT</license></package>
