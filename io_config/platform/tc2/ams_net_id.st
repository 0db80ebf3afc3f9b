(* Tc2_System T_AmsNetId (Beckhoff Infosys, Tc2_System, "Data types"): an AMS network
   id as text. *)
TYPE T_AmsNetId : STRING(23); END_TYPE
