<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>raapwaste_line</name>
  <version>0.1.0</version>
  <description>Several robots along one belt: the decentralised piece-claiming protocol.</description>
  <maintainer email="maintainers@raapwaste.org">RaapWaste maintainers</maintainer>
  <license>Apache-2.0</license>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
