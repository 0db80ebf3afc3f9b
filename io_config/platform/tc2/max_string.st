(* Tc2_System T_MaxString and MAX_STRING_LENGTH (Beckhoff Infosys, Tc2_System, "Data
   types" and "Global constants"). Part of the capsule-plc ST platform library. *)
TYPE T_MaxString : STRING(255); END_TYPE
VAR_GLOBAL CONSTANT
    MAX_STRING_LENGTH : UDINT := 255;
END_VAR
