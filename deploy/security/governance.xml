<?xml version="1.0" encoding="UTF-8"?>
<!-- ecoflight's domain governance (DDS-Security 1.1, section 9.4.1.2). make-pki.sh signs this
     file with the permissions CA into OUTDIR/<identity>/governance.p7s; the unsigned file is not
     read by any participant. Every domain ecoflight can use (0-232): only authenticated
     participants join, liveliness is encrypted, and every topic has read and write access control
     and encrypted payloads (AES-GCM). Endpoint discovery (topic and type names, QoS) is not
     encrypted: with it encrypted, Fast DDS 2.9.1 left about 1 endpoint pair in 4 secured missions
     unmatched for good (docs/security.md, "A Fast DDS 2.9 flaw"). docs/security.md explains each
     choice. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>232</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>NONE</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>false</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
