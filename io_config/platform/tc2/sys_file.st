// platform namespaces: SysFile SysTypes SysDir CmpErrors
(* CODESYS's SysFile library as TwinCAT code names it (SysFile.SysFileOpen,
   SysFile.SysTypes.RTS_IEC_HANDLE, SysDir.CmpErrors.Errors.ERR_OK, ...), over the file
   functions of file_blocks.st: files only under the allowed folder
   (function_blocks/st_runtime/tc2_files.py). Documented semantics (CODESYS online help,
   SysFile: SysFileOpen, SysFileClose, SysFileRead, SysFileWrite, SysFileDelete): a
   function returns the handle or the byte count and puts its RTS_IEC_RESULT where
   pResult points (when it is not 0); ACCESS_MODE AM_READ, AM_WRITE, AM_APPEND and their
   _PLUS forms, every file opened in binary. The result codes: ERR_OK is 0, every other
   one is not; their numbers are this library's (compare names, not numbers), named
   Errors.ERR_OK (qualified, so that no project's own ERR_OK clashes). The names
   of the four namespaces reach these items and nothing else is told apart: SysDir.X is
   X as SysFile.X is. *)
TYPE RTS_IEC_HANDLE : LWORD; END_TYPE
TYPE RTS_IEC_RESULT : UDINT; END_TYPE
TYPE RTS_IEC_SIZE : LWORD; END_TYPE

VAR_GLOBAL CONSTANT
    RTS_INVALID_HANDLE : RTS_IEC_HANDLE := 16#FFFFFFFFFFFFFFFF;
END_VAR

TYPE ACCESS_MODE : (AM_READ := 0, AM_WRITE := 1, AM_APPEND := 2, AM_READ_PLUS := 3,
    AM_WRITE_PLUS := 4, AM_APPEND_PLUS := 5) UDINT; END_TYPE

{attribute 'qualified_only'}
TYPE Errors : (ERR_OK := 0, ERR_FAILED := 1, ERR_PARAMETER := 2, ERR_NOBUFFER := 3,
    ERR_NO_OBJECT := 4, ERR_NO_ACCESS_RIGHTS := 5, ERR_INVALID_HANDLE := 6) UDINT; END_TYPE

(* The RTS_IEC_RESULT of an ADS return code of file_blocks.st's functions. *)
FUNCTION SYSFILE_RESULT_OF_ADS : RTS_IEC_RESULT
VAR_INPUT
    nAdsErr : UDINT;
END_VAR
CASE nAdsErr OF
    0: SYSFILE_RESULT_OF_ADS := Errors.ERR_OK;
    1795: SYSFILE_RESULT_OF_ADS := Errors.ERR_INVALID_HANDLE;
    1796: SYSFILE_RESULT_OF_ADS := Errors.ERR_NO_ACCESS_RIGHTS;
    1803: SYSFILE_RESULT_OF_ADS := Errors.ERR_PARAMETER;
    1804: SYSFILE_RESULT_OF_ADS := Errors.ERR_NO_OBJECT;
ELSE
    SYSFILE_RESULT_OF_ADS := Errors.ERR_FAILED;
END_CASE
END_FUNCTION

FUNCTION SYSFILE_HANDLE_OK : BOOL
VAR_INPUT
    hFile : RTS_IEC_HANDLE;
END_VAR
SYSFILE_HANDLE_OK := hFile >= 1 AND hFile <= 65535;
END_FUNCTION

FUNCTION SysFileOpen : RTS_IEC_HANDLE
VAR_INPUT
    szFile : T_MaxString;
    am : ACCESS_MODE;
    pResult : POINTER TO RTS_IEC_RESULT;
END_VAR
VAR
    nMode : DWORD;
    nHandle : DINT;
    nResult : RTS_IEC_RESULT;
END_VAR
CASE am OF
    AM_READ: nMode := FOPEN_MODEREAD;
    AM_WRITE: nMode := FOPEN_MODEWRITE;
    AM_APPEND: nMode := FOPEN_MODEAPPEND;
    AM_READ_PLUS: nMode := FOPEN_MODEREAD OR FOPEN_MODEPLUS;
    AM_WRITE_PLUS: nMode := FOPEN_MODEWRITE OR FOPEN_MODEPLUS;
    AM_APPEND_PLUS: nMode := FOPEN_MODEAPPEND OR FOPEN_MODEPLUS;
END_CASE
nHandle := PLATFORM_FILE_OPEN(szFile, nMode OR FOPEN_MODEBINARY);
IF nHandle > 0 THEN
    SysFileOpen := DINT_TO_LWORD(nHandle);
    nResult := Errors.ERR_OK;
ELSE
    SysFileOpen := RTS_INVALID_HANDLE;
    nResult := SYSFILE_RESULT_OF_ADS(DINT_TO_UDINT(-nHandle));
END_IF
IF pResult <> 0 THEN
    pResult^ := nResult;
END_IF
END_FUNCTION

FUNCTION SysFileClose : RTS_IEC_RESULT
VAR_INPUT
    hFile : RTS_IEC_HANDLE;
END_VAR
IF SYSFILE_HANDLE_OK(hFile) THEN
    SysFileClose := SYSFILE_RESULT_OF_ADS(PLATFORM_FILE_CLOSE(LWORD_TO_UINT(hFile)));
ELSE
    SysFileClose := Errors.ERR_INVALID_HANDLE;
END_IF
END_FUNCTION

FUNCTION SysFileDelete : RTS_IEC_RESULT
VAR_INPUT
    szFileName : T_MaxString;
END_VAR
SysFileDelete := SYSFILE_RESULT_OF_ADS(PLATFORM_FILE_DELETE(szFileName));
END_FUNCTION

FUNCTION SysFileWrite : RTS_IEC_SIZE
VAR_INPUT
    hFile : RTS_IEC_HANDLE;
    pbyBuffer : POINTER TO BYTE;
    ulSize : RTS_IEC_SIZE;
    pResult : POINTER TO RTS_IEC_RESULT;
END_VAR
VAR
    nWritten : DINT;
    nResult : RTS_IEC_RESULT := Errors.ERR_INVALID_HANDLE;
END_VAR
IF SYSFILE_HANDLE_OK(hFile) THEN
    nWritten := PLATFORM_FILE_WRITE(LWORD_TO_UINT(hFile), pbyBuffer, LWORD_TO_UDINT(ulSize));
    IF nWritten >= 0 THEN
        SysFileWrite := DINT_TO_LWORD(nWritten);
        nResult := Errors.ERR_OK;
    ELSE
        nResult := SYSFILE_RESULT_OF_ADS(DINT_TO_UDINT(-nWritten));
    END_IF
END_IF
IF pResult <> 0 THEN
    pResult^ := nResult;
END_IF
END_FUNCTION

FUNCTION SysFileRead : RTS_IEC_SIZE
VAR_INPUT
    hFile : RTS_IEC_HANDLE;
    pbyBuffer : POINTER TO BYTE;
    ulSize : RTS_IEC_SIZE;
    pResult : POINTER TO RTS_IEC_RESULT;
END_VAR
VAR
    nRead : DINT;
    nResult : RTS_IEC_RESULT := Errors.ERR_INVALID_HANDLE;
END_VAR
IF SYSFILE_HANDLE_OK(hFile) THEN
    nRead := PLATFORM_FILE_READ(LWORD_TO_UINT(hFile), pbyBuffer, LWORD_TO_UDINT(ulSize));
    IF nRead >= 0 THEN
        SysFileRead := DINT_TO_LWORD(nRead);
        nResult := Errors.ERR_OK;
    ELSE
        nResult := SYSFILE_RESULT_OF_ADS(DINT_TO_UDINT(-nRead));
    END_IF
END_IF
IF pResult <> 0 THEN
    pResult^ := nResult;
END_IF
END_FUNCTION
