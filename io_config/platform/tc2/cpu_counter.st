(* GETCPUCOUNTER (Beckhoff Infosys, Tc2_System): a relative 64-bit count in 100 ns
   ticks, as two UDINT halves. Here: the task clock at the start of the cycle. *)
{attribute 'python' := 'function_blocks.st_runtime.tc2_system:cpu_counter'}
FUNCTION PLATFORM_CPU_COUNTER : LWORD
END_FUNCTION

FUNCTION_BLOCK GETCPUCOUNTER
VAR_OUTPUT
    cpuCntLoDW : UDINT;
    cpuCntHiDW : UDINT;
END_VAR
VAR
    count : LWORD;
END_VAR
count := PLATFORM_CPU_COUNTER();
cpuCntLoDW := LWORD_TO_UDINT(count AND 16#FFFFFFFF);
cpuCntHiDW := LWORD_TO_UDINT(SHR(count, 32));
END_FUNCTION_BLOCK
