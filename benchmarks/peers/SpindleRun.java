// One timed SPINdle run: the steps of spindle.ReasonerMain.runReasoner, with process CPU per step.
//
//   java -cp spindle.jar:JAXB-jars:. SpindleRun THEORY.dfl CONCLUSIONS|- [key=value ...]
//
// key=value are SPINdle configuration properties (reasoner.ambiguityPropagation=true, ...).
// The stdout line starting SPINDLE_RESULT is one JSON object: wall and process-CPU seconds of load (parse the
// DFL file), index (regular form, defeater removal) and reason (getConclusions), the JVM's own
// uptime before main, and the number of conclusions per tag.  With a CONCLUSIONS path, every
// conclusion is written there as "TAG LITERAL" lines.
import java.io.File;
import java.io.PrintWriter;
import java.lang.management.ManagementFactory;
import java.util.Hashtable;
import java.util.Map;
import java.util.TreeMap;

import spindle.Reasoner;
import spindle.core.dom.Conclusion;
import spindle.core.dom.ConclusionType;
import spindle.core.dom.Literal;
import spindle.sys.Conf;

public class SpindleRun {
    private static double cpu(com.sun.management.OperatingSystemMXBean os) {
        return os.getProcessCpuTime() / 1e9;
    }

    /** The literal as DFL text, without the "(X)" SPINdle prints for an atom without arguments. */
    private static String name(Literal l) {
        String mode = l.getMode().getName();
        return ("".equals(mode) ? "" : "[" + mode + "]") + (l.isNegation() ? "-" : "") + l.getName();
    }

    /** Peak RSS of this process since exec (VmHWM), in MB; -1 without /proc. */
    private static double peakMb() {
        try {
            for (String line : java.nio.file.Files.readAllLines(java.nio.file.Paths.get("/proc/self/status"))) {
                if (line.startsWith("VmHWM:")) return Long.parseLong(line.replaceAll("[^0-9]", "")) / 1024.0;
            }
        } catch (Exception e) {
            // fall through
        }
        return -1;
    }

    public static void main(String[] args) throws Exception {
        double jvmStart = ManagementFactory.getRuntimeMXBean().getUptime() / 1e3;
        com.sun.management.OperatingSystemMXBean os =
                (com.sun.management.OperatingSystemMXBean) ManagementFactory.getOperatingSystemMXBean();
        Map<String, String> conf = new Hashtable<>();
        conf.put("app.showResult", "false");
        conf.put("app.showStatistics", "false");
        conf.put("app.showProgress", "false");
        conf.put("log.level", "OFF");
        for (int i = 2; i < args.length; i++) {
            String[] kv = args[i].split("=", 2);
            conf.put(kv[0], kv[1]);
        }
        double c0 = cpu(os);
        long t0 = System.nanoTime();
        Conf.initializeApplicationContext(conf);
        Reasoner reasoner = new Reasoner();
        reasoner.loadTheory(new File(args[0]));
        int rules = reasoner.getTheory().getFactsAndAllRules().size();
        boolean defeaters = reasoner.getTheory().getDefeatersCount() > 0;
        double c1 = cpu(os);
        long t1 = System.nanoTime();
        reasoner.transformTheoryToRegularForm();
        if (defeaters) reasoner.removeDefeater();
        double c2 = cpu(os);
        long t2 = System.nanoTime();
        Map<Literal, Map<ConclusionType, Conclusion>> concl = reasoner.getConclusions();
        double c3 = cpu(os);
        long t3 = System.nanoTime();

        Map<String, Integer> counts = new TreeMap<>();
        PrintWriter out = "-".equals(args[1]) ? null : new PrintWriter(args[1], "UTF-8");
        for (Map.Entry<Literal, Map<ConclusionType, Conclusion>> e : concl.entrySet()) {
            for (ConclusionType ct : e.getValue().keySet()) {
                counts.merge(ct.getSymbol(), 1, Integer::sum);
                if (out != null) out.println(ct.getSymbol() + " " + name(e.getKey()));
            }
        }
        if (out != null) out.close();
        StringBuilder tags = new StringBuilder();
        for (Map.Entry<String, Integer> e : counts.entrySet()) {
            if (tags.length() > 0) tags.append(", ");
            tags.append('"').append(e.getKey()).append("\": ").append(e.getValue());
        }
        System.out.println(String.format(java.util.Locale.ROOT,
                "SPINDLE_RESULT {\"rules\": %d, \"jvm_start_s\": %.4f, \"load_s\": %.4f, \"index_s\": %.4f, "
                        + "\"reason_s\": %.4f, \"total_s\": %.4f, \"load_cpu\": %.4f, \"index_cpu\": %.4f, "
                        + "\"reason_cpu\": %.4f, \"cpu_s\": %.4f, \"keys\": %d, \"peak_mb\": %.1f, \"tags\": {%s}}",
                rules, jvmStart, (t1 - t0) / 1e9, (t2 - t1) / 1e9, (t3 - t2) / 1e9, (t3 - t0) / 1e9,
                c1 - c0, c2 - c1, c3 - c2, c3 - c0, concl.size(), peakMb(), tags));
        System.exit(0);
    }
}
