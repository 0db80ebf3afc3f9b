(* The task's system information (Beckhoff Infosys, TC3 PLC, PlcTaskSystemInfo and
   PlcAppSystemInfo; Tc2_System, GETCURTASKINDEX). TwinCAT_SystemInfoVarList is a
   global of a structure here, so TwinCAT_SystemInfoVarList._TaskInfo[i].CycleCount
   reads as in TwinCAT. Every task is task 1 of its own: GETCURTASKINDEX gives 1 and
   refreshes _TaskInfo[1] from the calling task, as TwinCAT code reads _TaskInfo at the
   index GETCURTASKINDEX gave it. *)
TYPE PlcTaskSystemInfo :
STRUCT
    ObjId : UDINT;
    CycleTime : UDINT;
    Priority : UINT;
    AdsPort : UINT;
    CycleCount : UDINT;
    DcTaskTime : LINT;
    LastExecTime : UDINT;
    FirstCycle : BOOL;
    CycleTimeExceeded : BOOL;
    InCallAfterOutputUpdate : BOOL;
    RTViolation : BOOL;
    TaskName : STRING(63);
END_STRUCT
END_TYPE

TYPE PlcAppSystemInfo :
STRUCT
    ObjId : UDINT;
    TaskCnt : UDINT;
    OnlineChangeCnt : UDINT;
    Flags : DWORD;
    AdsPort : UINT;
    BootDataLoaded : BOOL;
    OldBootData : BOOL;
    AppTimestamp : DT;
    KeepOutputsOnBP : BOOL;
    ShutdownInProgress : BOOL;
    LicensesPending : BOOL;
    BSODOccured : BOOL;
    LoggedIn : BOOL;
    AppName : STRING(63);
    ProjectName : STRING(63);
END_STRUCT
END_TYPE

TYPE ST_TwinCAT_SystemInfoVarList :
STRUCT
    _TaskInfo : ARRAY[1..4] OF PlcTaskSystemInfo;
    _AppInfo : PlcAppSystemInfo;
END_STRUCT
END_TYPE

VAR_GLOBAL
    TwinCAT_SystemInfoVarList : ST_TwinCAT_SystemInfoVarList;
END_VAR

{attribute 'python' := 'function_blocks.st_runtime.tc2_system:task_cycle_time'}
FUNCTION PLATFORM_TASK_CYCLE_TIME : UDINT
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_system:task_cycle_count'}
FUNCTION PLATFORM_TASK_CYCLE_COUNT : UDINT
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_system:task_first_cycle'}
FUNCTION PLATFORM_TASK_FIRST_CYCLE : BOOL
END_FUNCTION

FUNCTION_BLOCK GETCURTASKINDEX
VAR_OUTPUT
    index : BYTE;
END_VAR
index := 1;
TwinCAT_SystemInfoVarList._TaskInfo[1].CycleTime := PLATFORM_TASK_CYCLE_TIME();
TwinCAT_SystemInfoVarList._TaskInfo[1].CycleCount := PLATFORM_TASK_CYCLE_COUNT();
TwinCAT_SystemInfoVarList._TaskInfo[1].FirstCycle := PLATFORM_TASK_FIRST_CYCLE();
END_FUNCTION_BLOCK

FUNCTION GETCURTASKINDEXEX : DINT
GETCURTASKINDEXEX := 1;
TwinCAT_SystemInfoVarList._TaskInfo[1].CycleTime := PLATFORM_TASK_CYCLE_TIME();
TwinCAT_SystemInfoVarList._TaskInfo[1].CycleCount := PLATFORM_TASK_CYCLE_COUNT();
TwinCAT_SystemInfoVarList._TaskInfo[1].FirstCycle := PLATFORM_TASK_FIRST_CYCLE();
END_FUNCTION
